// Internal: the pixel data of one deep part read through OpenEXRCore, chunk by chunk in parallel
// on oneTBB. Two passes: the count tables of every chunk (decompressed once), then, once the
// caller has checked the counts and allocated, the sample data, unpacked straight into the
// caller's per-sample arrays. Every failure throws Error with the caller's "path: part N: " label.
#pragma once

#include <Imath/ImathBox.h>

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace deep::detail {

/// Where the samples of one file channel go. A HALF channel is converted to float (exactly);
/// a FLOAT or UINT channel is copied as raw 32-bit words, so mask and NaN bits survive.
struct SampleTarget {
    char* base = nullptr;   ///< sample 0 of the image
    std::size_t stride = 4; ///< bytes between samples: 4, or 8 for a half of a 64-bit mask
};

enum class CoreChannelType { Uint = 0, Half = 1, Float = 2 };

struct CoreChannel {
    std::string name;
    CoreChannelType type;
};

class CoreDeepPart {
public:
    /// Opens part `part` of `path`, which the caller has found to be deep with `dataWindow`.
    CoreDeepPart(const std::string& path, int part, const Imath::Box2i& dataWindow,
                 std::string label);
    ~CoreDeepPart();
    CoreDeepPart(const CoreDeepPart&) = delete;
    CoreDeepPart& operator=(const CoreDeepPart&) = delete;

    /// The part's channels in file order (alphabetical).
    const std::vector<CoreChannel>& channels() const { return channels_; }

    /// Fills `counts` (width * height of the data window, row by row) from every chunk's table;
    /// every entry is written (the chunks are checked to tile the window exactly).
    void readCounts(std::uint32_t* counts, int threads);

    /// Rows a chunk spans: 1 for a deep scanline part (deep compressions hold one line a
    /// chunk), the tile height for a tiled part.
    int chunkRows() const;

    /// The chunks holding rows [y0, y1] of the data window, and the rows they span together
    /// (whole chunk rows: y0 rounded down, y1 up to the chunk grid, clipped to the window).
    struct ChunkSpan {
        std::size_t begin = 0, end = 0; ///< chunk indices, in file order
        int y0 = 0, y1 = -1;            ///< rows they cover
    };
    ChunkSpan chunksForRows(int y0, int y1) const;

    /// Reads the sample data of the chunks in `span`. `offsets` are the prefix sums of the counts
    /// readCounts gave for the rows span.y0 ... span.y1 (their pixel count + 1 values, starting
    /// at 0); `targets` has one entry per channel, in channels() order, pointing at the sample
    /// of offset 0.
    void readSamples(const ChunkSpan& span, const std::uint64_t* offsets,
                     const std::vector<SampleTarget>& targets, int threads);

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
    std::vector<CoreChannel> channels_;
};

} // namespace deep::detail
