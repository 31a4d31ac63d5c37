// How the streaming tools' process allocates: per-block arrays of several MB are mapped and
// unmapped on their own, so a freed block goes back to the system instead of staying in a
// thread's malloc arena (glibc raises its mmap threshold to 32 MB after the first large free,
// and each thread's arena then keeps its own freed blocks: +170 MB peak on the 2048 x 1536
// holdout of docs/results/performance-stream.md).
#pragma once

#include <deep/run_options.h>

namespace deeptools {

/// Call once at the start of main(), before any thread allocates. No-op outside glibc.
void mapLargeBlocksAlone();

/// `progress` that first hands the free pages of every malloc arena back to the system
/// (malloc_trim): called once a block, it keeps the blocks' smaller arrays from piling up.
deep::ProgressCallback trimmingHeap(deep::ProgressCallback progress);

} // namespace deeptools
