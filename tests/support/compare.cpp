#include "compare.h"

#include <cstring>
#include <sstream>

namespace deeptest {
namespace {

template <typename T>
std::size_t firstBitDiff(const T* a, const T* b, std::size_t n) {
    for (std::size_t i = 0; i < n; ++i)
        if (std::memcmp(&a[i], &b[i], sizeof(T)) != 0) return i;
    return n;
}

} // namespace

std::string bitDifference(const deep::DeepImage& a, const deep::DeepImage& b) {
    std::ostringstream out;
    if (a.dataWindow() != b.dataWindow()) return "data windows differ";
    if (a.displayWindow() != b.displayWindow()) return "display windows differ";
    if (a.channelCount() != b.channelCount()) return "channel counts differ";
    for (int c = 0; c < a.channelCount(); ++c) {
        if (b.findChannel(a.channels()[c].name) < 0) return "channel " + a.channels()[c].name + " missing";
        if (b.channels()[b.findChannel(a.channels()[c].name)].type != a.channels()[c].type)
            return "channel " + a.channels()[c].name + " changed type";
    }
    if (a.offsets() != b.offsets()) return "sample counts differ";
    const std::size_t n = a.sampleCount();
    auto report = [&](const std::string& what, std::size_t i) {
        out << what << " differs at sample " << i;
        return out.str();
    };
    std::size_t i;
    if ((i = firstBitDiff(a.zFront(), b.zFront(), n)) < n) return report("Z", i);
    if ((i = firstBitDiff(a.zBack(), b.zBack(), n)) < n) return report("ZBack", i);
    if ((i = firstBitDiff(a.masks(), b.masks(), n)) < n) return report("mask", i);
    if ((i = firstBitDiff(a.flags(), b.flags(), n)) < n) return report("flags", i);
    for (int c = 0; c < a.channelCount(); ++c) {
        const int cb = b.findChannel(a.channels()[c].name);
        if (a.channels()[c].type == deep::ChannelType::Uint) {
            if ((i = firstBitDiff(a.uintData(c), b.uintData(cb), n)) < n) return report(a.channels()[c].name, i);
        } else if ((i = firstBitDiff(a.channelData(c), b.channelData(cb), n)) < n) {
            return report(a.channels()[c].name, i);
        }
    }
    return {};
}

} // namespace deeptest
