// The streamed operations: each a work stage over row_pipeline.h's blocks, calling the library's
// whole-image operation on the block.
#include "defocus_stream.h"
#include "flat_row_writer.h"
#include "flatten_rows.h"
#include "holdout_run.h"
#include "op_support.h"
#include "row_pipeline.h"

#include <deep/error.h>
#include <deep/flag_edit.h>
#include <deep/stream_ops.h>
#include <deep/tidy.h>

#include <algorithm>
#include <chrono>
#include <deque>
#include <mutex>

namespace deep {

namespace {

void keep(const FlattenStats& total, FlattenStats* stats) {
    if (stats) {
        *stats = total;
    } else if (total.nonFiniteValues || total.alphaClamped || total.badDepths) {
        logWarning("flatten: sanitised " + std::to_string(total.nonFiniteValues) +
                   " non-finite value(s), " + std::to_string(total.alphaClamped) +
                   " alpha(s) outside [0,1], " + std::to_string(total.badDepths) + " bad depth(s)");
    }
}

FlatImage flatOutput(const DeepRowReader& input, const FlattenOptions& options) {
    // The output channels depend only on the channels, which every block shares.
    try {
        return FlatImage(input.dataWindow(), input.displayWindow(),
                         flattenChannelNames(input.shape(), options));
    } catch (const Error& e) {
        throw Error(input.path() + ": " + e.what());
    }
}

} // namespace

FlatImage flattenFile(DeepRowReader& input, const FlattenOptions& options,
                      const StreamOptions& stream, FlattenStats* stats, StreamReport* report) {
    FlatImage out = flatOutput(input, options);
    FlattenStats total;
    FlattenOptions block = options;
    block.progress = {};
    block.threads = 0; // the pipeline's arena
    const Box2i& w = input.dataWindow();
    detail::runRowPipeline(
        {&input}, w.min.y, w.max.y, detail::filterReachRows(options), stream, "flatten",
        input.path() + ": ",
        [&](detail::RowSlot& s) {
            detail::flattenRows(*s.inputs[0], block, s.rows.y0, s.rows.y1, out, &total);
        },
        {}, report);
    keep(total, stats);
    return out;
}

void flattenFileTo(DeepRowReader& input, const std::string& path, const FlattenOptions& options,
                   const FlatWriteOptions& write, const StreamOptions& stream, FlattenStats* stats,
                   StreamReport* report) {
    std::vector<std::string> names;
    try {
        names = flattenChannelNames(input.shape(), options);
    } catch (const Error& e) {
        throw Error(input.path() + ": " + e.what());
    }
    const Box2i& w = input.dataWindow();
    FlatWriteOptions rows = write;
    rows.threads = 1; // each block is compressed by the pipeline thread that writes it
    detail::FlatRowWriter writer(path, w, input.displayWindow(), names, rows);
    // Each block's flat rows, from the work stage to the writing one (both in block order).
    std::mutex doneMutex;
    std::deque<FlatImage> done;
    FlattenStats total;
    FlattenOptions block = options;
    block.progress = {};
    block.threads = 0; // the pipeline's arena
    detail::runRowPipeline(
        {&input}, w.min.y, w.max.y, detail::filterReachRows(options), stream, "flatten",
        input.path() + ": ",
        [&](detail::RowSlot& s) {
            FlatImage out(Box2i(Imath::V2i(w.min.x, s.rows.y0), Imath::V2i(w.max.x, s.rows.y1)),
                          input.displayWindow(), names);
            detail::flattenRows(*s.inputs[0], block, s.rows.y0, s.rows.y1, out, &total);
            const std::lock_guard<std::mutex> lock(doneMutex);
            done.push_back(std::move(out));
        },
        [&](detail::RowSlot&) {
            FlatImage out;
            {
                const std::lock_guard<std::mutex> lock(doneMutex);
                out = std::move(done.front());
                done.pop_front();
            }
            writer.writeRows(out);
        },
        report);
    writer.finish();
    keep(total, stats);
}

StreamReport mergeFiles(const std::vector<MergeFileInput>& inputs, const std::string& output,
                        const MergeOptions& options, const WriteOptions& write,
                        const StreamOptions& stream) {
    if (inputs.empty()) throw Error("merge needs at least one input");
    std::vector<DeepRowReader*> readers;
    for (const MergeFileInput& in : inputs) {
        if (!in.reader) throw Error("merge: null input");
        readers.push_back(in.reader);
    }
    // A sample-free image over the block's rows of the union window, merged last: every block's
    // result then spans the union's columns and has the flags the whole merge would have.
    Box2i dataWindow, displayWindow;
    DeepImage frame;
    bool hasZ = false, hasZBack = false, hasMasks = false;
    ChannelType depthType = ChannelType::Half;
    for (const DeepRowReader* r : readers) {
        dataWindow = detail::unionOf(dataWindow, r->dataWindow());
        displayWindow = detail::unionOf(displayWindow, r->displayWindow());
        hasZ |= r->shape().hasZ();
        hasZBack |= r->shape().hasZBack();
        hasMasks |= r->shape().hasMasks();
        if (int(r->shape().depthType()) > int(depthType)) depthType = r->shape().depthType();
    }
    MergeOptions mo = options;
    mo.progress = {};
    mo.threads = 0;
    mo.tidy = false;
    TidyOptions to;
    to.limits = options.limits;
    StreamReport report;
    DeepRowWriter writer(output, dataWindow, displayWindow, write);
    StreamOptions so = stream;
    detail::runRowPipeline(
        readers, dataWindow.min.y, dataWindow.max.y, 0, so, "merge", "the merge of the inputs: ",
        [&](detail::RowSlot& s) {
            std::vector<const DeepImage*> blocks;
            for (std::size_t k = 0; k < inputs.size(); ++k) {
                if (inputs[k].matte) setMatte(*s.inputs[k], true);
                blocks.push_back(s.inputs[k]);
            }
            frame = DeepImage(Box2i(Imath::V2i(dataWindow.min.x, s.rows.y0),
                                    Imath::V2i(dataWindow.max.x, s.rows.y1)),
                              displayWindow, {});
            frame.setHasZ(hasZ);
            frame.setHasZBack(hasZBack);
            frame.setHasMasks(hasMasks);
            frame.setDepthType(depthType);
            blocks.push_back(&frame);
            s.result = merge(blocks, mo);
            if (options.tidy) {
                TidyStats t;
                s.result = tidy(s.result, to, &t);
                report.tidied.droppedSamples += t.droppedSamples;
                report.tidied.swappedDepths += t.swappedDepths;
                report.tidied.endlessVolumes += t.endlessVolumes;
                report.tidied.nonFiniteValues += t.nonFiniteValues;
                report.tidied.alphaClamped += t.alphaClamped;
                report.tidied.splits += t.splits;
                report.tidied.merges += t.merges;
            }
        },
        [&](detail::RowSlot& s) {
            writer.writeRows(s.result);
            // The next result is a new image: free this one now, not when the slot comes back.
            s.result = DeepImage();
        },
        &report);
    report.written = writer.finish();
    return report;
}

StreamReport editFile(DeepRowReader& input, const std::string& output, const Box2i& rows,
                      const Box2i& window, const BlockEdit& edit, const WriteOptions& write,
                      const StreamOptions& stream) {
    StreamReport report;
    DeepRowWriter writer(output, window, input.displayWindow(), write);
    const int y0 = std::max(rows.min.y, input.dataWindow().min.y);
    const int y1 = std::min(rows.max.y, input.dataWindow().max.y);
    detail::runRowPipeline(
        {&input}, y0, y1, 0, stream, "edit", input.path() + ": ",
        [&](detail::RowSlot& s) { edit(*s.inputs[0], s.result); },
        [&](detail::RowSlot& s) {
            writer.writeRows(s.result.pixelCount() ? s.result : *s.inputs[0]);
        },
        &report);
    report.written = writer.finish();
    return report;
}

namespace {

std::string heldLabel(const DeepRowReader& src, const DeepRowReader& mask) {
    return src.path() + " held out by " + mask.path() + ": ";
}

// holdout() of a block of src rows by the mask's rows there, into the slot's result.
void holdBlock(detail::RowSlot& s, const HoldoutOptions& options, detail::HoldoutRun& run) {
    HoldoutOptions ho = options;
    ho.progress = {};
    ho.threads = 0;
    run(*s.inputs[0], *s.inputs[1], ho, s.result);
}

// Results written and waiting to be reused: a holdout's result is several times its input, and
// mapping its pages afresh every block cost 12-14% of the CPU (docs/streaming.md). It never holds
// more images than the pipeline has in flight at once.
class SparePool {
public:
    void give(DeepImage& image) {
        std::lock_guard<std::mutex> lock(mutex_);
        spare_.push_back(std::move(image));
        image = DeepImage();
    }
    void take(DeepImage& image) {
        std::lock_guard<std::mutex> lock(mutex_);
        if (spare_.empty()) return;
        image = std::move(spare_.back());
        spare_.pop_back();
    }

private:
    std::mutex mutex_;
    std::deque<DeepImage> spare_; // not a vector: growing one copies its images (the move of a
                                  // DeepImage may throw, so it is not used)
};

} // namespace

StreamReport holdoutFile(DeepRowReader& src, DeepRowReader& mask, const std::string& output,
                         const HoldoutOptions& options, const WriteOptions& write,
                         const StreamOptions& stream) {
    StreamReport report;
    const Box2i& w = src.dataWindow();
    DeepRowWriter writer(output, w, src.displayWindow(), write);
    detail::HoldoutRun run;
    SparePool spare;
    detail::runRowPipeline(
        {&src, &mask}, w.min.y, w.max.y, 0, stream, "holdout", heldLabel(src, mask),
        [&](detail::RowSlot& s) {
            spare.take(s.result);
            holdBlock(s, options, run);
        },
        [&](detail::RowSlot& s) {
            writer.writeRows(s.result);
            spare.give(s.result);
        },
        &report);
    report.written = writer.finish();
    return report;
}

FlatImage holdoutFileFlat(DeepRowReader& src, DeepRowReader& mask, const HoldoutOptions& options,
                          const FlattenOptions& flatten, const StreamOptions& stream,
                          FlattenStats* stats, StreamReport* report) {
    // The channels holdout() gives src's (HALF as FLOAT), so the flatten's names are src's.
    FlatImage out = flatOutput(src, flatten);
    FlattenStats total;
    FlattenOptions fo = flatten;
    fo.progress = {};
    fo.threads = 0;
    const Box2i& w = src.dataWindow();
    detail::HoldoutRun run;
    detail::runRowPipeline(
        {&src, &mask}, w.min.y, w.max.y, detail::filterReachRows(flatten), stream, "holdout",
        heldLabel(src, mask),
        [&](detail::RowSlot& s) {
            holdBlock(s, options, run);
            detail::flattenRows(s.result, fo, s.rows.y0, s.rows.y1, out, &total);
        },
        {}, report);
    keep(total, stats);
    return out;
}

namespace {

void addDefocusStats(DefocusStats& total, const DefocusStats& s) {
    total.inputSamples += s.inputSamples;
    total.lockedSamples += s.lockedSamples;
    total.volumePieces += s.volumePieces;
    total.inFocusSamples += s.inFocusSamples;
    total.clampedSamples += s.clampedSamples;
    total.invalidDepthSamples += s.invalidDepthSamples;
    total.sanitisedValues += s.sanitisedValues;
    total.maxCocPx = std::max(total.maxCocPx, s.maxCocPx);
}

std::uint64_t samplesInRows(const DeepImage& image, int y0, int y1) {
    std::uint64_t n = 0;
    const Box2i& w = image.dataWindow();
    for (int y = std::max(y0, w.min.y); y <= std::min(y1, w.max.y); ++y)
        for (int x = w.min.x; x <= w.max.x; ++x) n += image.samples(x, y).count;
    return n;
}

// Blocks of at least twice the margin's rows (of the file's mean samples a row): each block
// decodes its margins again, so narrower blocks would mostly decode margins.
StreamOptions defocusBlocks(const DeepRowReader& input, const StreamOptions& stream, int halo) {
    StreamOptions so = stream;
    const Box2i& w = input.dataWindow();
    const std::uint64_t rows = w.isEmpty() ? 1 : std::uint64_t(w.max.y - w.min.y + 1);
    const std::uint64_t perRow = input.sampleCount() / rows + 1;
    so.blockSamples = std::max(so.blockSamples, perRow * 4 * std::uint64_t(halo));
    return so;
}

DefocusOptions blockOptions(const DefocusOptions& options) {
    DefocusOptions o = options;
    o.progress = {};
    o.threads = 0; // the pipeline's arena
    return o;
}

} // namespace

StreamReport defocusFile(DeepRowReader& input, const std::string& output,
                         const DefocusCamera& camera, const DefocusOptions& options,
                         const WriteOptions& write, const StreamOptions& stream,
                         DefocusStats* stats) {
    const auto start = std::chrono::steady_clock::now();
    StreamReport report;
    DefocusStats total;
    const DefocusOptions block = blockOptions(options);
    const Box2i& w = input.dataWindow();
    DeepRowWriter writer(output, w, input.displayWindow(), write);
    const int halo = detail::defocusReachRows(options);
    detail::runRowPipeline(
        {&input}, w.min.y, w.max.y, halo, defocusBlocks(input, stream, halo), "defocus",
        input.path() + ": ",
        [&](detail::RowSlot& s) {
            DefocusStats bs;
            s.result = detail::defocusRows(*s.inputs[0], camera, block, s.rows.y0, s.rows.y1,
                                           s.rows.y0, s.rows.y1, bs);
            // A streamed file's channels are fixed by its first block: ZBack always (the whole
            // image's defocus has it whenever the input has it or any output sample is thick).
            s.result.setHasZBack(true);
            bs.outputSamples = s.result.sampleCount();
            addDefocusStats(total, bs);
            total.outputSamples += bs.outputSamples;
        },
        [&](detail::RowSlot& s) { writer.writeRows(s.result); }, &report);
    report.written = writer.finish();
    total.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (stats) *stats = total;
    return report;
}

FlatImage defocusFileFlat(DeepRowReader& input, const DefocusCamera& camera,
                          const DefocusOptions& options, const FlattenOptions& flatten,
                          const StreamOptions& stream, DefocusStats* stats,
                          FlattenStats* flattenStats, StreamReport* report) {
    const auto start = std::chrono::steady_clock::now();
    FlatImage out = flatOutput(input, flatten);
    FlattenStats flatTotal;
    DefocusStats total;
    FlattenOptions fo = flatten;
    fo.progress = {};
    fo.threads = 0;
    const DefocusOptions block = blockOptions(options);
    const int filterRows = detail::filterReachRows(flatten);
    const Box2i& w = input.dataWindow();
    const int halo = detail::defocusReachRows(options) + filterRows;
    detail::runRowPipeline(
        {&input}, w.min.y, w.max.y, halo, defocusBlocks(input, stream, halo), "defocus",
        input.path() + ": ",
        [&](detail::RowSlot& s) {
            // The filter reads defocused rows beyond the block: defocus those too, count ours.
            const int y0 = std::max(w.min.y, s.rows.y0 - filterRows);
            const int y1 = std::min(w.max.y, s.rows.y1 + filterRows);
            DefocusStats bs;
            s.result =
                detail::defocusRows(*s.inputs[0], camera, block, y0, y1, s.rows.y0, s.rows.y1, bs);
            addDefocusStats(total, bs);
            total.outputSamples += samplesInRows(s.result, s.rows.y0, s.rows.y1);
            detail::flattenRows(s.result, fo, s.rows.y0, s.rows.y1, out, &flatTotal);
        },
        {}, report);
    keep(flatTotal, flattenStats);
    total.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (stats) *stats = total;
    return out;
}

} // namespace deep
