// Internal: the three-stage pipeline behind stream_ops.h. Blocks of output rows are planned from
// the inputs' sample counts; for each block, stage 1 reads every input's rows (with `halo` rows
// above and below, clipped to its window; an input the rows miss gives its empty shape()),
// stage 2 works on them, stage 3 consumes the result. All stages run in row order; up to three
// blocks are in flight, each in its own slot whose images keep their buffers from block to block.
#pragma once

#include <deep/deep_stream.h>
#include <deep/stream_ops.h>

#include <functional>
#include <vector>

namespace deep::detail {

struct RowBlock {
    int y0 = 0, y1 = -1;       ///< output rows
    std::uint64_t samples = 0; ///< of every input, halo included
};

/// One block in flight: its inputs (one per reader) and the work's result.
struct RowSlot {
    RowBlock rows;
    std::vector<DeepImage> blocks;  ///< one per input, read rows
    std::vector<DeepImage> empty;   ///< one per input, its shape (rows the input does not have)
    std::vector<DeepImage*> inputs; ///< per input: &blocks[k] or &empty[k]
    DeepImage result;
};

/// Runs the pipeline over output rows [y0, y1]. `work` fills slot.result (or writes elsewhere);
/// an Error it throws comes out as Error(workLabel + what). `consume` (may be empty) takes the
/// result. Progress counts output rows; a false return cancels (throws Cancelled naming
/// `operation`).
void runRowPipeline(const std::vector<DeepRowReader*>& inputs, int y0, int y1, int halo,
                    const StreamOptions& options, const char* operation,
                    const std::string& workLabel, const std::function<void(RowSlot&)>& work,
                    const std::function<void(RowSlot&)>& consume, StreamReport* report);

} // namespace deep::detail
