// The streamed operations: each a work stage over row_pipeline.h's blocks, calling the library's
// whole-image operation on the block.
#include "flatten_rows.h"
#include "op_support.h"
#include "row_pipeline.h"

#include <deep/error.h>
#include <deep/flag_edit.h>
#include <deep/stream_ops.h>
#include <deep/tidy.h>

#include <algorithm>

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

// holdout() of a block of src rows by the mask's rows there.
void holdBlock(detail::RowSlot& s, const HoldoutOptions& options) {
    HoldoutOptions ho = options;
    ho.progress = {};
    ho.threads = 0;
    s.result = holdout(*s.inputs[0], *s.inputs[1], ho);
}

} // namespace

StreamReport holdoutFile(DeepRowReader& src, DeepRowReader& mask, const std::string& output,
                         const HoldoutOptions& options, const WriteOptions& write,
                         const StreamOptions& stream) {
    StreamReport report;
    const Box2i& w = src.dataWindow();
    DeepRowWriter writer(output, w, src.displayWindow(), write);
    detail::runRowPipeline(
        {&src, &mask}, w.min.y, w.max.y, 0, stream, "holdout", heldLabel(src, mask),
        [&](detail::RowSlot& s) { holdBlock(s, options); },
        [&](detail::RowSlot& s) {
            writer.writeRows(s.result);
            // The next result is a new image: free this one now, not when the slot comes back.
            s.result = DeepImage();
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
    detail::runRowPipeline(
        {&src, &mask}, w.min.y, w.max.y, detail::filterReachRows(flatten), stream, "holdout",
        heldLabel(src, mask),
        [&](detail::RowSlot& s) {
            holdBlock(s, options);
            detail::flattenRows(s.result, fo, s.rows.y0, s.rows.y1, out, &total);
        },
        {}, report);
    keep(total, stats);
    return out;
}

} // namespace deep
