#include <deep/image_builder.h>

#include <deep/error.h>

#include "image_rows.h"
#include "op_support.h"

#include <algorithm>
#include <atomic>

namespace deep {

SampleBlock::SampleBlock(const std::vector<Channel>& channels)
    : floatValues(channels.size()), uintValues(channels.size()) {
    for (const Channel& c : channels) uint_.push_back(c.type == ChannelType::Uint);
}

std::size_t SampleBlock::addSample(float zf, float zb, Mask mask, Flags f) {
    const std::size_t i = zFront.size();
    zFront.push_back(zf);
    zBack.push_back(zb);
    masks.push_back(mask);
    flags.push_back(f);
    for (std::size_t c = 0; c < uint_.size(); ++c) {
        if (uint_[c])
            uintValues[c].resize(i + 1, 0u);
        else
            floatValues[c].resize(i + 1, 0.0f);
    }
    return i;
}

std::size_t SampleBlock::addSample(const DeepImage& image, std::size_t s) {
    const std::size_t i = zFront.size();
    zFront.push_back(image.zFront()[s]);
    zBack.push_back(image.zBack()[s]);
    masks.push_back(image.masks()[s]);
    flags.push_back(image.flags()[s]);
    for (int c = 0; c < image.channelCount(); ++c) {
        if (image.channels()[std::size_t(c)].type == ChannelType::Uint)
            uintValues[std::size_t(c)].push_back(image.uintData(c)[s]);
        else
            floatValues[std::size_t(c)].push_back(image.channelData(c)[s]);
    }
    return i;
}

void SampleBlock::endPixel() {
    counts.push_back(std::uint32_t(zFront.size() - pixelStart_));
    pixelStart_ = zFront.size();
}

void SampleBlock::endPixels(const std::uint32_t* n, std::size_t pixels) {
    std::size_t total = 0;
    for (std::size_t i = 0; i < pixels; ++i) total += n[i];
    if (total != zFront.size() - pixelStart_)
        throw Error("SampleBlock: " + std::to_string(pixels) + " pixels of " +
                    std::to_string(total) + " samples ended, but " +
                    std::to_string(zFront.size() - pixelStart_) + " were added");
    counts.insert(counts.end(), n, n + pixels);
    pixelStart_ = zFront.size();
}

void SampleBlock::clear() {
    counts.clear();
    zFront.clear();
    zBack.clear();
    masks.clear();
    flags.clear();
    for (auto& v : floatValues) v.clear();
    for (auto& v : uintValues) v.clear();
    pixelStart_ = 0;
}

namespace {

// Samples [from, from + n) of a column of a block: the samples it holds, the rest read as 0.
template <typename T>
void copyColumn(const std::vector<T>& column, std::size_t from, std::size_t n, T* dst) {
    const std::size_t have = column.size() > from ? std::min(column.size() - from, n) : 0;
    if (have) std::copy(column.data() + from, column.data() + from + have, dst);
    std::fill(dst + have, dst + n, T(0));
}

} // namespace

DeepImage assembleImage(const DeepImage& shape, const std::vector<SampleBlock>& blocks,
                        const RunOptions& options) {
    std::vector<BlockSlice> slices;
    slices.reserve(blocks.size());
    for (std::size_t b = 0; b < blocks.size(); ++b) {
        std::size_t n = 0;
        for (std::uint32_t c : blocks[b].counts) n += c;
        if (n != blocks[b].sampleCount())
            throw Error("assembleImage: block " + std::to_string(b) + " has samples in no pixel");
        slices.push_back({&blocks[b], 0, blocks[b].counts.size(), 0});
    }
    return assembleSlices(shape, slices, options);
}

DeepImage assembleSlices(const DeepImage& shape, const std::vector<BlockSlice>& slices,
                         const RunOptions& options) {
    DeepImage out;
    assembleSlices(shape, slices, out, options);
    return out;
}

void assembleSlices(const DeepImage& shape, const std::vector<BlockSlice>& slices, DeepImage& out,
                    const RunOptions& options) {
    detail::takeShape(shape, out); // the same as a new image, with the arrays' capacity kept
    std::vector<std::uint32_t> counts;
    counts.reserve(shape.pixelCount());
    std::vector<std::size_t> sampleCounts(slices.size(), 0);
    for (std::size_t k = 0; k < slices.size(); ++k) {
        const BlockSlice& sl = slices[k];
        if (sl.firstPixel + sl.pixels > sl.block->counts.size())
            throw Error("assembleImage: a slice ends past its block's pixels");
        if (sl.pixels > shape.pixelCount() - counts.size())
            throw Error("assembleImage: the blocks hold more pixels than the image");
        const auto first = sl.block->counts.begin() + std::ptrdiff_t(sl.firstPixel);
        counts.insert(counts.end(), first, first + std::ptrdiff_t(sl.pixels));
        std::size_t n = 0;
        for (auto it = first; it != first + std::ptrdiff_t(sl.pixels); ++it) n += *it;
        if (sl.firstSample + n > sl.block->sampleCount())
            throw Error("assembleImage: slice " + std::to_string(k) +
                        " has more samples than its block");
        sampleCounts[k] = n;
    }
    if (counts.size() != shape.pixelCount())
        throw Error("assembleImage: the blocks hold " + std::to_string(counts.size()) +
                    " pixels, the image has " + std::to_string(shape.pixelCount()));
    std::vector<std::size_t> firstPixel(slices.size() + 1, 0);
    for (std::size_t k = 0; k < slices.size(); ++k)
        firstPixel[k + 1] = firstPixel[k] + slices[k].pixels;
    // Every value is copied below: sized without zero-filling (and first-touching) it twice.
    out.resetForOverwrite(shape.dataWindow(), counts.data());

    std::atomic<bool> anyMask{false};
    const int nch = out.channelCount();
    detail::parallelFor(
        slices.size(), options.threads, 1, [&](const tbb::blocked_range<std::size_t>& r) {
            for (std::size_t k = r.begin(); k != r.end(); ++k) {
                const SampleBlock& blk = *slices[k].block;
                const std::size_t from = slices[k].firstSample, n = sampleCounts[k];
                const std::size_t at = out.sampleOffset(firstPixel[k]);
                copyColumn(blk.zFront, from, n, out.zFront() + at);
                copyColumn(blk.zBack, from, n, out.zBack() + at);
                copyColumn(blk.masks, from, n, out.masks() + at);
                copyColumn(blk.flags, from, n, out.flags() + at);
                bool masked = false;
                for (std::size_t i = 0; i < n && !masked; ++i)
                    masked = out.masks()[at + i] != kMaskEmpty || out.flags()[at + i] != 0;
                if (masked) anyMask = true;
                // By reference: a conditional with an empty temporary would copy the column.
                static const std::vector<float> noFloats;
                static const std::vector<std::uint32_t> noUints;
                for (int c = 0; c < nch; ++c) {
                    const std::size_t ch = std::size_t(c);
                    if (out.channels()[ch].type == ChannelType::Uint)
                        copyColumn(ch < blk.uintValues.size() ? blk.uintValues[ch] : noUints, from,
                                   n, out.uintData(c) + at);
                    else
                        copyColumn(ch < blk.floatValues.size() ? blk.floatValues[ch] : noFloats,
                                   from, n, out.channelData(c) + at);
                }
            }
        });
    if (anyMask) out.setHasMasks(true);
}

DeepImage buildImage(const DeepImage& shape, const RowBlockProducer& produce,
                     const BuildOptions& options) {
    if (options.rowsPerBlock < 1)
        throw Error(options.operation + ": rows a block must be at least 1");
    const int height = shape.height(), width = shape.width();
    const int y0 = shape.dataWindow().min.y;
    const std::size_t blocks =
        height > 0 ? std::size_t((height + options.rowsPerBlock - 1) / options.rowsPerBlock) : 0;
    std::vector<SampleBlock> parts(blocks, SampleBlock(shape.channels()));
    detail::ProgressReporter progress(options.progress, blocks);
    detail::parallelFor(blocks, options.threads, 1, [&](const tbb::blocked_range<std::size_t>& r) {
        for (std::size_t b = r.begin(); b != r.end(); ++b) {
            if (progress.cancelled()) return;
            const int first = y0 + int(b) * options.rowsPerBlock;
            const int last = std::min(y0 + height, first + options.rowsPerBlock);
            SampleBlock& blk = parts[b];
            produce(first, last, blk);
            if (blk.counts.size() != std::size_t(last - first) * std::size_t(width))
                throw Error(options.operation + ": rows " + std::to_string(first) + " to " +
                            std::to_string(last - 1) + " ended " +
                            std::to_string(blk.counts.size()) + " pixels, not " +
                            std::to_string(std::size_t(last - first) * std::size_t(width)));
            if (!progress.step()) return;
        }
    });
    progress.throwIfCancelled(options.operation);
    return assembleImage(shape, parts, {options.threads, {}});
}

} // namespace deep
