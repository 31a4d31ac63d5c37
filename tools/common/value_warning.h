// One warning line for an input holding numerically hostile values (NaN, infinities, alpha
// outside [0, 1], bad depths: deep/value_check.h), so no tool repairs or carries them silently.
#pragma once

#include <deep/deep_image.h>
#include <deep/value_check.h>

#include <string>

namespace deeptools {

/// When `image` (read from `file`) holds values the policy of docs/robustness.md repairs, prints
/// "tool: warning: file: <counts>; <treatment>" on stderr, unless `quiet`. Returns whether it did.
bool warnHostileValues(const std::string& tool, const std::string& file,
                       const deep::DeepImage& image, const std::string& treatment, int threads,
                       bool quiet = false);
/// The same from counts already made (deep::StreamReport::values of a streamed operation).
bool warnHostileValues(const std::string& tool, const std::string& file,
                       const deep::ValueCounts& counts, const std::string& treatment,
                       bool quiet = false);

} // namespace deeptools
