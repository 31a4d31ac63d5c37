#include <deep/error.h>
#include <deep/merge.h>
#include <deep/tidy.h>

#include "deep/radix_sort.h"
#include "op_support.h"

#include <tbb/enumerable_thread_specific.h>

#include <algorithm>
#include <cstring>
#include <map>
#include <string>

namespace deep {
namespace {

const char* typeName(ChannelType t) {
    return t == ChannelType::Uint ? "UINT" : "HALF/FLOAT";
}

std::vector<Channel> mergedChannels(const std::vector<const DeepImage*>& inputs) {
    std::map<std::string, std::pair<ChannelType, std::size_t>> types; // name -> type, first input
    for (std::size_t k = 0; k < inputs.size(); ++k)
        for (const Channel& c : inputs[k]->channels()) {
            auto [it, added] = types.emplace(c.name, std::make_pair(c.type, k));
            if (added) continue;
            ChannelType& t = it->second.first;
            if ((t == ChannelType::Uint) != (c.type == ChannelType::Uint))
                throw Error("cannot merge channel " + c.name + ": it is " + typeName(t) +
                            " in input " + std::to_string(it->second.second + 1) + " and " +
                            typeName(c.type) + " in input " + std::to_string(k + 1));
            if (c.type == ChannelType::Float) t = ChannelType::Float;
        }
    std::vector<Channel> channels;
    for (const auto& [name, t] : types) {
        Channel c;
        c.name = name;
        c.type = t.first;
        channels.push_back(c);
    }
    return channels;
}

// One input as the merge reads it: a pointer per output channel, null where it lacks the channel.
struct Source {
    const DeepImage* image;
    std::vector<const float*> values;
    std::vector<const std::uint32_t*> ids;
};

struct Ref {
    std::uint64_t
        depthKey; // orderedBits(Z) then orderedBits(ZBack): the first two keys of the order
    std::uint32_t input;
    std::size_t sample;
};

} // namespace

DeepImage merge(const std::vector<const DeepImage*>& inputs, const MergeOptions& options) {
    if (inputs.empty()) throw Error("merge needs at least one input");
    for (const DeepImage* in : inputs)
        if (!in) throw Error("merge: null input");
    Box2i dataWindow, displayWindow;
    bool hasZ = false, hasZBack = false, hasMasks = false;
    ChannelType depthType = ChannelType::Half;
    for (const DeepImage* in : inputs) {
        if (in->pixelCount() == 0) continue;
        dataWindow = detail::unionOf(dataWindow, in->dataWindow());
        displayWindow = detail::unionOf(displayWindow, in->displayWindow());
        hasZ |= in->hasZ();
        hasZBack |= in->hasZBack();
        hasMasks |= in->hasMasks();
        if (int(in->depthType()) > int(depthType)) depthType = in->depthType();
    }
    if (dataWindow.isEmpty()) throw Error("merge: every input has an empty data window");

    DeepImage out(dataWindow, displayWindow, mergedChannels(inputs));
    out.header() = inputs.front()->header();
    out.setHasZ(hasZ);
    out.setHasZBack(hasZBack);
    out.setHasMasks(hasMasks);
    out.setDepthType(depthType);
    out.setState(DeepState::Sorted);

    const int channels = out.channelCount();
    std::vector<Source> sources;
    for (const DeepImage* in : inputs) {
        if (in->pixelCount() == 0) continue;
        Source s{in, std::vector<const float*>(std::size_t(channels)),
                 std::vector<const std::uint32_t*>(std::size_t(channels))};
        for (int c = 0; c < channels; ++c) {
            const int ic = in->findChannel(out.channels()[c].name);
            if (ic < 0) continue;
            if (out.channels()[c].type == ChannelType::Uint)
                s.ids[c] = in->uintData(ic);
            else
                s.values[c] = in->channelData(ic);
        }
        sources.push_back(std::move(s));
    }

    // Count.
    const int width = out.width();
    std::vector<std::uint32_t> counts(out.pixelCount(), 0);
    detail::parallelFor(std::size_t(out.height()), options.threads, 4,
                        [&](const tbb::blocked_range<std::size_t>& r) {
                            for (std::size_t row = r.begin(); row != r.end(); ++row) {
                                const int y = dataWindow.min.y + int(row);
                                std::uint32_t* line = counts.data() + row * std::size_t(width);
                                for (const Source& s : sources) {
                                    const Box2i& w = s.image->dataWindow();
                                    if (y < w.min.y || y > w.max.y) continue;
                                    for (int x = w.min.x; x <= w.max.x; ++x)
                                        line[x - dataWindow.min.x] += s.image->sampleCount(x, y);
                                }
                            }
                        });
    out.setSampleCounts(counts);

    // Fill: gather each pixel's samples, put them in the total order, copy.
    auto less = [&](const Ref& a, const Ref& b) {
        if (a.depthKey != b.depthKey) return a.depthKey < b.depthKey;
        const Source& sa = sources[a.input];
        const Source& sb = sources[b.input];
        const DeepImage& ia = *sa.image;
        const DeepImage& ib = *sb.image;
        std::uint32_t ka, kb;
        if (ia.flags()[a.sample] != ib.flags()[b.sample])
            return ia.flags()[a.sample] < ib.flags()[b.sample];
        if (ia.masks()[a.sample] != ib.masks()[b.sample])
            return ia.masks()[a.sample] < ib.masks()[b.sample];
        for (int c = 0; c < channels; ++c) {
            if (out.channels()[c].type == ChannelType::Uint) {
                ka = sa.ids[c] ? sa.ids[c][a.sample] : 0;
                kb = sb.ids[c] ? sb.ids[c][b.sample] : 0;
            } else {
                ka = detail::orderedBits(sa.values[c] ? sa.values[c][a.sample] : 0.0f);
                kb = detail::orderedBits(sb.values[c] ? sb.values[c][b.sample] : 0.0f);
            }
            if (ka != kb) return ka < kb;
        }
        return false;
    };
    // Each input's samples of a pixel are usually in this order already (sorted inputs): then a
    // merge of the runs is linear where a sort of them all would be n log n. Samples that compare
    // equal have equal bits in every field copied, so any correct order gives the same output.
    struct Runs {
        std::vector<Ref> refs, merged;
        std::vector<std::size_t> bounds; // run k is refs[bounds[k], bounds[k + 1])
    };
    auto mergeRuns = [&](Runs& r) {
        while (r.bounds.size() > 2) {
            r.merged.resize(r.refs.size());
            std::size_t w = 1;
            for (std::size_t k = 0; k + 1 < r.bounds.size(); k += 2) {
                const std::size_t b0 = r.bounds[k], b1 = r.bounds[k + 1];
                const std::size_t b2 = k + 2 < r.bounds.size() ? r.bounds[k + 2] : b1;
                std::merge(r.refs.begin() + std::ptrdiff_t(b0), r.refs.begin() + std::ptrdiff_t(b1),
                           r.refs.begin() + std::ptrdiff_t(b1), r.refs.begin() + std::ptrdiff_t(b2),
                           r.merged.begin() + std::ptrdiff_t(b0), less);
                r.bounds[w++] = b2;
            }
            r.bounds.resize(w);
            std::swap(r.refs, r.merged);
        }
    };
    tbb::enumerable_thread_specific<Runs> scratch;
    // With tidy, the fill is the first half of the work and tidy the second.
    const std::size_t rows = std::size_t(out.height()), total = options.tidy ? 2 * rows : rows;
    detail::ProgressReporter progress(options.progress, total);
    detail::parallelFor(
        std::size_t(out.height()), options.threads, 4,
        [&](const tbb::blocked_range<std::size_t>& r) {
            Runs& runs = scratch.local();
            std::vector<Ref>& refs = runs.refs;
            for (std::size_t row = r.begin(); row != r.end(); ++row) {
                if (!progress.step()) return;
                const int y = dataWindow.min.y + int(row);
                for (int x = dataWindow.min.x; x <= dataWindow.max.x; ++x) {
                    const std::size_t p = out.pixelIndex(x, y);
                    if (out.sampleCount(p) == 0) continue;
                    refs.clear();
                    runs.bounds.assign(1, 0);
                    for (std::uint32_t k = 0; k < sources.size(); ++k) {
                        const DeepImage& in = *sources[k].image;
                        if (!in.contains(x, y)) continue;
                        const SampleRange s = in.samples(x, y);
                        if (s.count == 0) continue;
                        const float* zf = in.zFront();
                        const float* zb = in.zBack();
                        for (std::size_t i = s.begin; i < s.end(); ++i)
                            refs.push_back({std::uint64_t(detail::orderedBits(zf[i])) << 32 |
                                                detail::orderedBits(zb[i]),
                                            k, i});
                        const auto run = refs.end() - std::ptrdiff_t(s.count);
                        if (!std::is_sorted(run, refs.end(), less))
                            std::sort(run, refs.end(), less);
                        runs.bounds.push_back(refs.size());
                    }
                    mergeRuns(runs);
                    // Field by field: each loop writes one output array in order.
                    const std::size_t d = out.sampleOffset(p), n = refs.size();
                    float* zf = out.zFront() + d;
                    for (std::size_t j = 0; j < n; ++j)
                        zf[j] = sources[refs[j].input].image->zFront()[refs[j].sample];
                    float* zb = out.zBack() + d;
                    for (std::size_t j = 0; j < n; ++j)
                        zb[j] = sources[refs[j].input].image->zBack()[refs[j].sample];
                    Mask* masks = out.masks() + d;
                    for (std::size_t j = 0; j < n; ++j)
                        masks[j] = sources[refs[j].input].image->masks()[refs[j].sample];
                    Flags* flags = out.flags() + d;
                    for (std::size_t j = 0; j < n; ++j)
                        flags[j] = sources[refs[j].input].image->flags()[refs[j].sample];
                    for (int c = 0; c < channels; ++c) {
                        if (out.channels()[c].type == ChannelType::Uint) {
                            std::uint32_t* v = out.uintData(c) + d;
                            for (std::size_t j = 0; j < n; ++j) {
                                const std::uint32_t* from = sources[refs[j].input].ids[c];
                                v[j] = from ? from[refs[j].sample] : 0;
                            }
                        } else {
                            float* v = out.channelData(c) + d;
                            for (std::size_t j = 0; j < n; ++j) {
                                const float* from = sources[refs[j].input].values[c];
                                v[j] = from ? from[refs[j].sample] : 0.0f;
                            }
                        }
                    }
                }
            }
        });

    progress.throwIfCancelled("merge");
    if (!options.tidy) return out;
    TidyOptions t;
    t.threads = options.threads;
    t.limits = options.limits;
    if (options.progress)
        t.progress = [&](std::size_t done, std::size_t blocks) {
            return options.progress(rows + done * rows / blocks, total);
        };
    try {
        return tidy(out, t);
    } catch (const Cancelled&) {
        throw Cancelled("merge");
    }
}

} // namespace deep
