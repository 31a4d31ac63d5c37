// collapse(image): every sample is a hit over its mask bits. Rows in parallel (image_builder.h),
// each pixel through one PixelCollapser per thread.
#include "cluster.h"
#include "op_support.h"

#include <deep/collapse.h>
#include <deep/error.h>
#include <deep/image_builder.h>

#include <tbb/enumerable_thread_specific.h>

#include <algorithm>
#include <cstring>
#include <memory>

namespace deep {
namespace {

using detail::HitLayout;
using detail::PixelCollapser;
using detail::PixelHits;
using detail::PixelSamples;
using detail::PixelStats;

// Which image channel feeds each alpha and value of the hits, and which are carried unblended.
struct ChannelMap {
    HitLayout layout;
    std::vector<int> alphaChannel, valueChannel, carried;
    int id = -1;
    std::array<int, 3> normal{-1, -1, -1};
};

ChannelMap mapChannels(const DeepImage& image, const CollapseOptions& o) {
    ChannelMap m;
    if (o.byId) {
        if (o.idChannel.empty()) throw Error("collapse: clustering by id needs an id channel");
        m.id = image.findChannel(o.idChannel);
        if (m.id < 0) throw Error("collapse: the image has no id channel '" + o.idChannel + "'");
    }
    if (o.normalTolerance) {
        for (int k = 0; k < 3; ++k) {
            m.normal[std::size_t(k)] = image.findChannel(o.normalChannels[std::size_t(k)]);
            if (m.normal[std::size_t(k)] < 0 ||
                image.channels()[std::size_t(m.normal[std::size_t(k)])].type == ChannelType::Uint)
                throw Error("collapse: the normal key needs float channels " + o.normalChannels[0] +
                            ", " + o.normalChannels[1] + ", " + o.normalChannels[2]);
        }
    }
    std::vector<int> alphaIndex(std::size_t(image.channelCount()), -1);
    for (int c = 0; c < image.channelCount(); ++c) {
        const Channel& ch = image.channels()[std::size_t(c)];
        if (ch.type == ChannelType::Uint || c == m.id)
            m.carried.push_back(c);
        else if (ch.role == ChannelRole::Alpha) {
            alphaIndex[std::size_t(c)] = int(m.alphaChannel.size());
            m.alphaChannel.push_back(c);
            m.layout.alphaType.push_back(ch.type);
        }
    }
    m.layout.alphaCount = int(m.alphaChannel.size());
    for (int c = 0; c < image.channelCount(); ++c) {
        const Channel& ch = image.channels()[std::size_t(c)];
        if (ch.type == ChannelType::Uint || c == m.id || ch.role == ChannelRole::Alpha) continue;
        m.valueChannel.push_back(c);
        m.layout.valueAlpha.push_back(ch.alpha >= 0 ? alphaIndex[std::size_t(ch.alpha)] : -1);
        m.layout.valueType.push_back(ch.type);
    }
    return m;
}

struct Worker {
    Worker(const HitLayout& layout, const CollapseOptions& o) : collapser(layout, o) {}
    PixelCollapser collapser;
    PixelHits hits;
    PixelSamples samples;              // one row's
    std::vector<std::uint32_t> counts; // a pixel of the row
    PixelStats stats;
    bool thick = false; // a sample with ZBack != Z was made
};

// Appends a row's collapsed pixels (their samples in `s`, `counts` a pixel, the row's first pixel
// `first`) column by column; carried channels (UINT, the id) come from each sample's source
// hit, an index in its pixel.
void appendRow(const DeepImage& image, const ChannelMap& map, std::size_t first,
               const std::vector<std::uint32_t>& counts, const PixelSamples& s, SampleBlock& out,
               bool& thick) {
    const std::size_t na = map.alphaChannel.size(), nv = map.valueChannel.size();
    const std::size_t base = out.sampleCount(), n = s.size();
    out.zFront.insert(out.zFront.end(), s.zf.begin(), s.zf.end());
    out.zBack.insert(out.zBack.end(), s.zb.begin(), s.zb.end());
    out.masks.insert(out.masks.end(), s.mask.begin(), s.mask.end());
    out.flags.insert(out.flags.end(), s.flags.begin(), s.flags.end());
    for (std::size_t k = 0; k < n && !thick; ++k) thick = s.zb[k] != s.zf[k];
    auto strided = [&](int channel, const std::vector<float>& from, std::size_t stride,
                       std::size_t at) {
        std::vector<float>& column = out.floatValues[std::size_t(channel)];
        column.resize(base + n);
        for (std::size_t k = 0; k < n; ++k) column[base + k] = from[k * stride + at];
    };
    for (std::size_t a = 0; a < na; ++a) strided(map.alphaChannel[a], s.alpha, na, a);
    for (std::size_t v = 0; v < nv; ++v) strided(map.valueChannel[v], s.value, nv, v);
    for (int c : map.carried) {
        const bool isUint = image.channels()[std::size_t(c)].type == ChannelType::Uint;
        if (isUint)
            out.uintValues[std::size_t(c)].resize(base + n);
        else
            out.floatValues[std::size_t(c)].resize(base + n);
        std::size_t k = 0;
        for (std::size_t p = 0; p < counts.size(); ++p) {
            const std::size_t in = image.sampleOffset(first + p);
            for (std::uint32_t j = 0; j < counts[p]; ++j, ++k) {
                const std::size_t from = in + s.source[k];
                if (isUint)
                    out.uintValues[std::size_t(c)][base + k] = image.uintData(c)[from];
                else
                    out.floatValues[std::size_t(c)][base + k] = image.channelData(c)[from];
            }
        }
    }
    out.endPixels(counts.data(), counts.size());
}

std::uint64_t idOf(const DeepImage& image, int c, std::size_t k) {
    if (image.channels()[std::size_t(c)].type == ChannelType::Uint) return image.uintData(c)[k];
    std::uint32_t bits;
    std::memcpy(&bits, &image.channelData(c)[k], sizeof bits);
    return bits;
}

void loadPixel(const DeepImage& image, const ChannelMap& m, std::size_t p, PixelHits& h) {
    const SampleRange r = image.samples(p);
    const std::size_t n = r.end() - r.begin;
    h.mask.assign(image.masks() + r.begin, image.masks() + r.end());
    h.zf.assign(image.zFront() + r.begin, image.zFront() + r.end());
    h.zb.assign(image.zBack() + r.begin, image.zBack() + r.end());
    h.flags.assign(image.flags() + r.begin, image.flags() + r.end());
    h.id.resize(n);
    for (std::size_t k = 0; k < n; ++k)
        h.id[k] = m.id >= 0 ? idOf(image, m.id, r.begin + k) : detail::kNoId;
    // Channel by channel into the hits' interleaved arrays.
    const auto gather = [&](const auto& channels, std::vector<float>& to) {
        const std::size_t nc = channels.size();
        to.resize(n * nc);
        for (std::size_t c = 0; c < nc; ++c) {
            const int ch = channels[c];
            const float* from = ch >= 0 ? image.channelData(ch) + r.begin : nullptr;
            for (std::size_t k = 0; k < n; ++k) to[k * nc + c] = from ? from[k] : 0.0f;
        }
    };
    gather(m.normal, h.normal);
    gather(m.alphaChannel, h.alpha);
    gather(m.valueChannel, h.value);
}

} // namespace

DeepImage collapse(const DeepImage& image, const CollapseOptions& options, CollapseStats* stats) {
    const ChannelMap map = mapChannels(image, options);
    const int width = image.width();
    const int y0 = image.dataWindow().min.y;
    tbb::enumerable_thread_specific<std::unique_ptr<Worker>> workers;
    const BuildOptions build{1, options.threads, options.progress, "collapse"};
    DeepImage out = buildImage(
        detail::emptyLike(image, image.dataWindow()),
        [&](int first, int last, SampleBlock& block) {
            auto& worker = workers.local();
            if (!worker) worker = std::make_unique<Worker>(map.layout, options);
            for (int y = first; y < last; ++y) {
                const std::size_t row = std::size_t(y - y0) * std::size_t(width);
                worker->samples.clear();
                worker->counts.clear();
                for (int x = 0; x < width; ++x) {
                    loadPixel(image, map, row + std::size_t(x), worker->hits);
                    worker->counts.push_back(
                        detail::collapsePixel(worker->collapser, worker->hits, worker->samples,
                                              worker->stats, image.dataWindow().min.x + x, y));
                }
                appendRow(image, map, row, worker->counts, worker->samples, block, worker->thick);
            }
        },
        build);

    CollapseStats total;
    bool thick = image.hasZBack();
    for (const auto& worker : workers) {
        if (!worker) continue;
        total.copiedSamples += worker->stats.copied;
        total.layeringRepairs += worker->stats.repairs;
        total.limitMerges += worker->stats.merges;
        total.pixelsOverLimit += worker->stats.overLimit;
        total.maxMergeCost = std::max(total.maxMergeCost, worker->stats.maxMergeCost);
        thick = thick || worker->thick;
    }
    out.setHasZBack(thick);
    out.setState(total.copiedSamples ? DeepState::Messy : DeepState::Sorted);
    if (stats) {
        total.inputSamples = image.sampleCount();
        total.outputSamples = out.sampleCount();
        *stats = total;
    }
    return out;
}

} // namespace deep
