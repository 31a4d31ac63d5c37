// DeepImage: a deep image in structure-of-arrays form.
//
// Conventions shared by the whole library:
// - Pixel (x, y) is in the image's data window, y down as in OpenEXR (scanline order). Within a
//   pixel the subpixel grid runs bottom to top (see mask.h).
// - Colour channels are premultiplied by their alpha. Depth is distance along the camera's view
//   axis in scene units, larger is farther; zBack >= zFront, equal for a point sample.
// - Samples of a pixel are contiguous: sample i of the pixel at index p lives at
//   sampleOffset(p) + i in every per-sample array. No per-pixel or per-sample heap allocation.
// - Operations document what sample order they accept; the image itself carries no ordering
//   guarantee beyond what state() claims.
#pragma once

#include <deep/channel.h>
#include <deep/flags.h>
#include <deep/mask.h>

#include <Imath/ImathBox.h>
#include <OpenEXR/ImfHeader.h>

#include <cstddef>
#include <cstdint>
#include <memory>
#include <new>
#include <utility>
#include <vector>

namespace deep {

using Box2i = Imath::Box2i; ///< inclusive min and max, as in OpenEXR

/// OpenEXR's deepImageState attribute; absent in a file means Messy.
enum class DeepState { Messy = 0, Sorted = 1, NonOverlapping = 2, Tidy = 3 };
const char* toString(DeepState s);

/// The samples of one pixel, as indices into the image's per-sample arrays.
struct SampleRange {
    std::size_t begin = 0;
    std::uint32_t count = 0;
    std::size_t end() const { return begin + count; }
};

namespace detail {
// Storage of DeepImage's arrays: from malloc, except that an array of 4 MB or more is aligned to
// 2 MB and asks for transparent huge pages (Linux), so that first touching it takes one page
// fault per 2 MB instead of one per 4 KB (a fifth of a read's samples were in the fault path).
void* allocateSampleStorage(std::size_t bytes);
void freeSampleStorage(void* p) noexcept;

// DeepImage's arrays are sized without initialising: resizeSamples() zeroes when asked, and a
// reader that overwrites every value does not pay for zero-filling (and first-touching) the pages
// twice.
template <typename T>
struct UninitializedAllocator : std::allocator<T> {
    using value_type = T;
    template <typename U>
    struct rebind {
        using other = UninitializedAllocator<U>;
    };
    UninitializedAllocator() = default;
    template <typename U>
    UninitializedAllocator(const UninitializedAllocator<U>&) noexcept {}
    T* allocate(std::size_t n) {
        if (n > std::size_t(-1) / sizeof(T)) throw std::bad_array_new_length();
        return static_cast<T*>(allocateSampleStorage(n * sizeof(T)));
    }
    void deallocate(T* p, std::size_t) noexcept { freeSampleStorage(p); }
    template <typename U>
    void construct(U* p) noexcept {
        ::new (static_cast<void*>(p)) U;
    }
    template <typename U, typename... Args>
    void construct(U* p, Args&&... args) {
        ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
    }
};
} // namespace detail

class DeepImage {
public:
    DeepImage() = default;
    /// An image with every pixel empty. The display window defaults to the data window.
    DeepImage(const Box2i& dataWindow, std::vector<Channel> channels);
    DeepImage(const Box2i& dataWindow, const Box2i& displayWindow, std::vector<Channel> channels);

    // --- Geometry ---
    const Box2i& dataWindow() const { return dataWindow_; }
    const Box2i& displayWindow() const { return displayWindow_; }
    void setDisplayWindow(const Box2i& w) { displayWindow_ = w; }
    int width() const { return dataWindow_.isEmpty() ? 0 : dataWindow_.max.x - dataWindow_.min.x + 1; }
    int height() const { return dataWindow_.isEmpty() ? 0 : dataWindow_.max.y - dataWindow_.min.y + 1; }
    std::size_t pixelCount() const { return std::size_t(width()) * std::size_t(height()); }
    /// Index of pixel (x, y) (absolute coordinates inside the data window).
    std::size_t pixelIndex(int x, int y) const {
        return std::size_t(y - dataWindow_.min.y) * std::size_t(width()) + std::size_t(x - dataWindow_.min.x);
    }
    bool contains(int x, int y) const { return dataWindow_.intersects(Imath::V2i(x, y)); }

    // --- Channels ---
    const std::vector<Channel>& channels() const { return channels_; }
    int channelCount() const { return int(channels_.size()); }
    int findChannel(const std::string& name) const { return deep::findChannel(channels_, name); }
    /// Adds a channel (values 0 for existing samples) and returns its index. Roles are reassigned.
    int addChannel(const Channel& channel);

    // --- Sample counts ---
    std::size_t sampleCount() const { return offsets_.empty() ? 0 : offsets_.back(); }
    std::uint32_t sampleCount(std::size_t pixel) const {
        return std::uint32_t(offsets_[pixel + 1] - offsets_[pixel]);
    }
    std::uint32_t sampleCount(int x, int y) const { return sampleCount(pixelIndex(x, y)); }
    std::size_t sampleOffset(std::size_t pixel) const { return offsets_[pixel]; }
    SampleRange samples(std::size_t pixel) const {
        return {std::size_t(offsets_[pixel]), sampleCount(pixel)};
    }
    SampleRange samples(int x, int y) const { return samples(pixelIndex(x, y)); }
    /// pixelCount() + 1 prefix sums of the per-pixel counts (a std::vector whose allocator does
    /// not zero what resizing adds).
    using OffsetArray = std::vector<std::uint64_t, detail::UninitializedAllocator<std::uint64_t>>;
    const OffsetArray& offsets() const { return offsets_; }

    /// Sets every pixel's sample count (pixelCount() values, row by row) and sizes every per-sample
    /// array to match; sample values are zero. Throws Error when the total passes `maxSamples`.
    void setSampleCounts(const std::uint32_t* counts, std::uint64_t maxSamples = ~std::uint64_t(0));
    void setSampleCounts(const std::vector<std::uint32_t>& counts) { setSampleCounts(counts.data()); }
    /// Makes this the image of the rows of `dataWindow` with the given per-pixel counts, keeping
    /// its channels, display window, header and flags. Per-sample values are left unset, for a
    /// reader that overwrites every one; the arrays keep their capacity, so reading block after
    /// block into one image allocates only when a block holds more samples than any before.
    /// Throws Error when the total passes `maxSamples`.
    void resetForOverwrite(const Box2i& dataWindow, const std::uint32_t* counts,
                           std::uint64_t maxSamples = ~std::uint64_t(0));
    /// Per-pixel counts, row by row.
    std::vector<std::uint32_t> sampleCounts() const;

    // --- Per-sample arrays (sampleCount() long) ---
    float* zFront() { return zFront_.data(); }
    const float* zFront() const { return zFront_.data(); }
    float* zBack() { return zBack_.data(); }
    const float* zBack() const { return zBack_.data(); }
    Mask* masks() { return masks_.data(); }
    const Mask* masks() const { return masks_.data(); }
    Flags* flags() { return flags_.data(); }
    const Flags* flags() const { return flags_.data(); }
    /// Values of a Half or Float channel (half values are held exactly as floats).
    float* channelData(int c) { return floatData_[std::size_t(c)].data(); }
    const float* channelData(int c) const { return floatData_[std::size_t(c)].data(); }
    /// Values of a Uint channel.
    std::uint32_t* uintData(int c) { return uintData_[std::size_t(c)].data(); }
    const std::uint32_t* uintData(int c) const { return uintData_[std::size_t(c)].data(); }

    // --- What the file had, so writing is honest ---
    /// The file had a Z channel (else zFront is 0 and Z is not written).
    bool hasZ() const { return hasZ_; }
    void setHasZ(bool v) { hasZ_ = v; }
    /// ZBack is written when set or when any sample has zBack != zFront.
    bool hasZBack() const { return hasZBack_; }
    void setHasZBack(bool v) { hasZBack_ = v; }
    ChannelType depthType() const { return depthType_; }
    void setDepthType(ChannelType t) { depthType_ = t; }
    /// Mask and flag channels are written when set (legacy images stay legacy).
    bool hasMasks() const { return hasMasks_; }
    void setHasMasks(bool v) { hasMasks_ = v; }
    /// What the image claims about its sample order (written as deepImageState).
    DeepState state() const { return state_; }
    void setState(DeepState s) { state_ = s; }

    /// Every other header attribute of the part it came from; carried through on write. The
    /// writer overrides type, windows, channels, compression (unless asked) and deepImageState.
    Imf::Header& header() { return header_; }
    const Imf::Header& header() const { return header_; }

    /// Heap bytes held by the sample data (not counting the header).
    std::size_t memoryBytes() const;

private:
    template <typename T>
    using SampleArray = std::vector<T, detail::UninitializedAllocator<T>>;

    void setOffsets(const std::uint32_t* counts, std::uint64_t maxSamples);
    void resizeSamples(std::size_t n, bool zero);

    Box2i dataWindow_{Imath::V2i(0, 0), Imath::V2i(-1, -1)};
    Box2i displayWindow_{Imath::V2i(0, 0), Imath::V2i(-1, -1)};
    std::vector<Channel> channels_;
    OffsetArray offsets_ = OffsetArray(1, 0);
    SampleArray<float> zFront_, zBack_;
    SampleArray<Mask> masks_;
    SampleArray<Flags> flags_;
    std::vector<SampleArray<float>> floatData_;         // one per channel; empty for Uint channels
    std::vector<SampleArray<std::uint32_t>> uintData_; // one per channel; empty unless Uint
    bool hasZ_ = true;
    bool hasZBack_ = false;
    ChannelType depthType_ = ChannelType::Float;
    bool hasMasks_ = false;
    DeepState state_ = DeepState::Messy;
    Imf::Header header_;
};

} // namespace deep
