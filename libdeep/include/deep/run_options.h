// What every operation's options share: a thread count and, for long operations, a progress
// and cancel hook. Each operation's options struct holds these fields itself (`threads`,
// `progress`); operations with no setting of their own take RunOptions.
#pragma once

#include <cstddef>
#include <functional>

namespace deep {

/// Called by a long operation as it goes, from its worker threads one call at a time: `done` of
/// `total` units of work (row blocks, rows or pixels: the operation's own). Returning false
/// cancels: the operation stops within one unit of work per thread and throws Cancelled (error.h);
/// nothing partial is returned.
using ProgressCallback = std::function<bool(std::size_t done, std::size_t total)>;

struct RunOptions {
    int threads = 0; ///< 0 = all cores; results never depend on it
    ProgressCallback progress;
};

} // namespace deep
