#include <deep/deep_image.h>
#include <deep/error.h>

#include <string>
#include <type_traits>

namespace deep {

const char* toString(DeepState s) {
    switch (s) {
    case DeepState::Messy: return "messy";
    case DeepState::Sorted: return "sorted";
    case DeepState::NonOverlapping: return "non-overlapping";
    case DeepState::Tidy: return "tidy";
    }
    return "?";
}

DeepImage::DeepImage(const Box2i& dataWindow, std::vector<Channel> channels)
    : DeepImage(dataWindow, dataWindow, std::move(channels)) {}

DeepImage::DeepImage(const Box2i& dataWindow, const Box2i& displayWindow,
                     std::vector<Channel> channels)
    : dataWindow_(dataWindow), displayWindow_(displayWindow), channels_(std::move(channels)) {
    assignRoles(channels_);
    floatData_.resize(channels_.size());
    uintData_.resize(channels_.size());
    offsets_.assign(pixelCount() + 1, 0);
}

int DeepImage::addChannel(const Channel& channel) {
    if (findChannel(channel.name) >= 0) throw Error("channel " + channel.name + " already exists");
    channels_.push_back(channel);
    assignRoles(channels_);
    floatData_.emplace_back();
    uintData_.emplace_back();
    if (channel.type == ChannelType::Uint) uintData_.back().assign(sampleCount(), 0);
    else floatData_.back().assign(sampleCount(), 0.0f);
    return int(channels_.size()) - 1;
}

void DeepImage::setOffsets(const std::uint32_t* counts, std::uint64_t maxSamples) {
    const std::size_t n = pixelCount();
    offsets_.resize(n + 1);
    std::uint64_t total = 0;
    offsets_[0] = 0;
    for (std::size_t p = 0; p < n; ++p) {
        total += counts[p];
        if (total > maxSamples)
            throw Error("image has more than " + std::to_string(maxSamples) + " samples");
        offsets_[p + 1] = total;
    }
}

void DeepImage::setSampleCounts(const std::uint32_t* counts, std::uint64_t maxSamples) {
    setOffsets(counts, maxSamples);
    resizeSamples(std::size_t(offsets_.back()), true);
}

void DeepImage::resetForOverwrite(const Box2i& dataWindow, const std::uint32_t* counts,
                                  std::uint64_t maxSamples) {
    dataWindow_ = dataWindow;
    setOffsets(counts, maxSamples);
    resizeSamples(std::size_t(offsets_.back()), false);
}

std::vector<std::uint32_t> DeepImage::sampleCounts() const {
    std::vector<std::uint32_t> counts(pixelCount());
    for (std::size_t p = 0; p < counts.size(); ++p) counts[p] = sampleCount(p);
    return counts;
}

void DeepImage::resizeSamples(std::size_t n, bool zero) {
    // Zeroed: every sample starts at zero whatever was there before. Not zeroed: cleared first,
    // so growing past the capacity does not copy the old values.
    auto size = [&](auto& v) {
        using T = typename std::decay_t<decltype(v)>::value_type;
        if (zero) {
            v.assign(n, T(0));
        } else {
            v.clear();
            v.resize(n);
        }
    };
    size(zFront_);
    size(zBack_);
    size(masks_);
    size(flags_);
    for (std::size_t c = 0; c < channels_.size(); ++c) {
        if (channels_[c].type == ChannelType::Uint) {
            size(uintData_[c]);
            floatData_[c].clear();
        } else {
            size(floatData_[c]);
            uintData_[c].clear();
        }
    }
}

std::size_t DeepImage::memoryBytes() const {
    std::size_t bytes = offsets_.capacity() * sizeof(std::uint64_t);
    bytes += (zFront_.capacity() + zBack_.capacity()) * sizeof(float);
    bytes += masks_.capacity() * sizeof(Mask) + flags_.capacity() * sizeof(Flags);
    for (const auto& v : floatData_) bytes += v.capacity() * sizeof(float);
    for (const auto& v : uintData_) bytes += v.capacity() * sizeof(std::uint32_t);
    return bytes;
}

} // namespace deep
