#include <deep/image_builder.h>

#include <deep/error.h>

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

// A value column of a block: the samples it holds, the rest read as 0.
template <typename T>
void copyColumn(const std::vector<T>& column, std::size_t n, T* dst) {
    const std::size_t have = std::min(column.size(), n);
    std::copy(column.begin(), column.begin() + std::ptrdiff_t(have), dst);
    std::fill(dst + have, dst + n, T(0));
}

} // namespace

DeepImage assembleImage(const DeepImage& shape, const std::vector<SampleBlock>& blocks,
                        const RunOptions& options) {
    DeepImage out = detail::emptyLike(shape, shape.dataWindow());
    out.setHasMasks(shape.hasMasks());
    out.setHasZBack(shape.hasZBack());
    std::vector<std::uint32_t> counts;
    counts.reserve(shape.pixelCount());
    for (const SampleBlock& b : blocks) {
        if (b.counts.size() > shape.pixelCount() - counts.size())
            throw Error("assembleImage: the blocks hold more pixels than the image");
        counts.insert(counts.end(), b.counts.begin(), b.counts.end());
    }
    if (counts.size() != shape.pixelCount())
        throw Error("assembleImage: the blocks hold " + std::to_string(counts.size()) +
                    " pixels, the image has " + std::to_string(shape.pixelCount()));
    std::vector<std::size_t> firstPixel(blocks.size() + 1, 0);
    for (std::size_t b = 0; b < blocks.size(); ++b) {
        std::size_t n = 0;
        for (std::uint32_t c : blocks[b].counts) n += c;
        if (n != blocks[b].sampleCount())
            throw Error("assembleImage: block " + std::to_string(b) + " has samples in no pixel");
        firstPixel[b + 1] = firstPixel[b] + blocks[b].counts.size();
    }
    out.setSampleCounts(counts);

    std::atomic<bool> anyMask{false};
    const int nch = out.channelCount();
    detail::parallelFor(
        blocks.size(), options.threads, 1, [&](const tbb::blocked_range<std::size_t>& r) {
            for (std::size_t b = r.begin(); b != r.end(); ++b) {
                const SampleBlock& blk = blocks[b];
                const std::size_t at = out.sampleOffset(firstPixel[b]);
                const std::size_t n = blk.sampleCount();
                std::copy(blk.zFront.begin(), blk.zFront.end(), out.zFront() + at);
                std::copy(blk.zBack.begin(), blk.zBack.end(), out.zBack() + at);
                std::copy(blk.masks.begin(), blk.masks.end(), out.masks() + at);
                std::copy(blk.flags.begin(), blk.flags.end(), out.flags() + at);
                bool masked = false;
                for (std::size_t i = 0; i < n && !masked; ++i)
                    masked = blk.masks[i] != kMaskEmpty || blk.flags[i] != 0;
                if (masked) anyMask = true;
                for (int c = 0; c < nch; ++c) {
                    const std::size_t k = std::size_t(c);
                    if (out.channels()[k].type == ChannelType::Uint)
                        copyColumn(k < blk.uintValues.size() ? blk.uintValues[k]
                                                             : std::vector<std::uint32_t>{},
                                   n, out.uintData(c) + at);
                    else
                        copyColumn(k < blk.floatValues.size() ? blk.floatValues[k]
                                                              : std::vector<float>{},
                                   n, out.channelData(c) + at);
                }
            }
        });
    if (anyMask) out.setHasMasks(true);
    return out;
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
