// Operations on whole files, a block of rows at a time (docs/streaming.md): memory holds a few
// blocks of samples, not the image, and the next block is decoded while this one is worked on
// and the one before is encoded (a three-stage oneTBB pipeline). Each block is given to the
// library's whole-image operation (flatten, merge, tidy, holdout), whose result for a pixel
// depends only on that pixel or, for a filtered flatten, on neighbours within the filter's reach,
// which the block is read with. So the results have the bits the whole-image path gives
// (tests/stream_ops_test.cpp checks this on real files).
#pragma once

#include <deep/deep_state.h>
#include <deep/deep_stream.h>
#include <deep/defocus.h>
#include <deep/flat_image.h>
#include <deep/flat_io.h>
#include <deep/flatten.h>
#include <deep/holdout.h>
#include <deep/merge.h>
#include <deep/run_options.h>
#include <deep/tidy.h>
#include <deep/value_check.h>

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace deep {

struct StreamOptions {
    /// Samples of all inputs together that a block of rows aims at (a block holds at least one
    /// chunk row of each file). At the default a block of the usual four-channel file decodes to
    /// about 20 MB, and three are in flight.
    std::uint64_t blockSamples = std::uint64_t(1) << 19;
    int threads = 0;           ///< 0 = all cores; results never depend on it
    ProgressCallback progress; ///< in output rows (run_options.h)
    /// Count each input's hostile values (value_check.h) into StreamReport::values.
    bool countValues = false;
};

/// What a streamed operation read and wrote.
struct StreamReport {
    std::vector<ValueCounts> values;        ///< per input, with StreamOptions::countValues
    std::vector<std::size_t> repairedFlags; ///< per input (DeepRowReader::repairedFlags)
    std::uint64_t samplesRead = 0;          ///< of every input
    std::size_t blocks = 0;                 ///< blocks of rows
    std::uint64_t largestBlockSamples = 0;  ///< samples of all inputs in the largest block
    StateReport written;                    ///< the deep output's measured state
    TidyStats tidied;                       ///< mergeFiles with MergeOptions::tidy: what tidy did
};

/// flatten() of the whole part `input` reads, block by block. `report` (optional) gets the
/// reader's figures.
FlatImage flattenFile(DeepRowReader& input, const FlattenOptions& options,
                      const StreamOptions& stream = {}, FlattenStats* stats = nullptr,
                      StreamReport* report = nullptr);

/// flattenFile() into the flat OpenEXR file `path`: each block's rows are written (compressed on
/// the pipeline's threads) once flattened, while the next blocks are read and flattened. The
/// file's bytes are those of writeFlatImage(path, flattenFile(...), write).
void flattenFileTo(DeepRowReader& input, const std::string& path, const FlattenOptions& options,
                   const FlatWriteOptions& write, const StreamOptions& stream = {},
                   FlattenStats* stats = nullptr, StreamReport* report = nullptr);

/// One input of mergeFiles: its samples marked matte first when `matte` (flag_edit.h).
struct MergeFileInput {
    DeepRowReader* reader = nullptr;
    bool matte = false;
};

/// merge() (with options.tidy, then tidy()) of the inputs, written to `output` block by block.
/// The inputs are read in lock-step over the rows of the union of their data windows.
StreamReport mergeFiles(const std::vector<MergeFileInput>& inputs, const std::string& output,
                        const MergeOptions& options = {}, const WriteOptions& write = {},
                        const StreamOptions& stream = {});

/// holdout() of `src` by `mask`, written to `output` block by block (src's windows).
StreamReport holdoutFile(DeepRowReader& src, DeepRowReader& mask, const std::string& output,
                         const HoldoutOptions& options = {}, const WriteOptions& write = {},
                         const StreamOptions& stream = {});

/// A per-pixel operation on a file, block by block: `edit(block, result)` either changes `block` in
/// place (leaving `result` alone) or makes `result` the block's output (which may hold fewer
/// columns and rows, as cropBox() gives). Rows [rows.min.y, rows.max.y] of the input are read;
/// the output file has data window `window`, whose rows the results must fill in order. The
/// operation must not depend on pixels outside a block: selections, edits, depth crops and box
/// crops do not. Errors from `edit` name the input file.
using BlockEdit = std::function<void(DeepImage& block, DeepImage& result)>;
StreamReport editFile(DeepRowReader& input, const std::string& output, const Box2i& rows,
                      const Box2i& window, const BlockEdit& edit, const WriteOptions& write = {},
                      const StreamOptions& stream = {});

/// defocus() of the whole part `input` reads, block by block: each block of output rows is
/// defocused from its rows and the rows a footprint can reach from above and below (the circle
/// of confusion clamped to `options.maxRadiusPx`, plus two rows), read with it, so the result has
/// the whole-image defocus's bits and memory holds a few blocks with their margins. `stats`
/// (optional) sums the blocks' (every input sample counted once, maxCocPx the largest, seconds
/// the whole call).
StreamReport defocusFile(DeepRowReader& input, const std::string& output,
                         const DefocusCamera& camera, const DefocusOptions& options,
                         const WriteOptions& write = {}, const StreamOptions& stream = {},
                         DefocusStats* stats = nullptr);

/// flatten() of defocus(), block by block, without writing the deep result (the margins widened
/// by the flatten filter's reach).
FlatImage defocusFileFlat(DeepRowReader& input, const DefocusCamera& camera,
                          const DefocusOptions& options, const FlattenOptions& flatten,
                          const StreamOptions& stream = {}, DefocusStats* stats = nullptr,
                          FlattenStats* flattenStats = nullptr, StreamReport* report = nullptr);

/// flatten() of holdout(src, mask), block by block, without writing the deep result.
FlatImage holdoutFileFlat(DeepRowReader& src, DeepRowReader& mask, const HoldoutOptions& options,
                          const FlattenOptions& flatten, const StreamOptions& stream = {},
                          FlattenStats* stats = nullptr, StreamReport* report = nullptr);

} // namespace deep
