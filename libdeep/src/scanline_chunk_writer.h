// Internal: a single-part deep scanline file of one-line chunks (NO_COMPRESSION or ZIPS) written
// without OpenEXR's C++ writer: OpenEXR's header (Imf::Header::writeTo), its offset table and its
// chunk layout, ZIPS chunks compressed with libdeflate at the header's zip level, the lines of a
// block encoded in parallel (oneTBB) and written in order. OpenEXR reads the files as its own.
#pragma once

#include <OpenEXR/ImfHeader.h>

#include <cstddef>
#include <cstdint>
#include <fstream>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

namespace deep::detail {

/// Where one file channel's values come from: `base` + i * `stride` is sample i of the block.
struct LineSource {
    enum Kind : std::uint8_t {
        Copy32,      ///< four bytes stored as they are (FLOAT or UINT in memory and in the file)
        FloatToHalf, ///< a float in memory, HALF in the file (Imath's rounding)
        UintToFloat, ///< a uint32 in memory, its value as a FLOAT in the file
    };
    Kind kind;
    const char* base;
    std::size_t stride;
};

class ScanlineChunkWriter {
public:
    /// True when the writer can store a part with this header (deep scanline, NO_COMPRESSION or
    /// ZIPS, lines top to bottom).
    static bool handles(const Imf::Header& header);

    /// Writes the header (made a deep scanline header with its chunk count) and an empty offset
    /// table; throws Error naming `path`.
    ScanlineChunkWriter(const std::string& path, Imf::Header header);
    ~ScanlineChunkWriter();

    /// Lines [y0, y1], the next ones, `width` pixels each: `offsets` (width * lines + 1 entries)
    /// are the first sample of each pixel, counted from the block's first sample; `sources` hold
    /// one entry per channel of the header in its (name) order.
    void writeLines(int y0, int y1, int width, const std::uint64_t* offsets,
                    const std::vector<LineSource>& sources);

    /// Writes the offset table and closes the file; throws Error unless every line was written.
    void close();

    /// A thread's buffers while it encodes lines.
    struct Scratch {
        std::vector<unsigned char> raw, work, table;
    };

private:
    // One line's sample data, as the file stores it uncompressed, into s.raw.
    void serialize(Scratch& s, std::size_t first, std::size_t n,
                   const std::vector<LineSource>& sources) const;
    // One line's chunk, as stored, into `out`.
    void encode(int y, Scratch& s, std::vector<unsigned char>& out, int width,
                const std::uint64_t* offsets, const std::vector<LineSource>& sources) const;

    std::string path_;
    std::ofstream file_;
    bool zip_ = false;
    int level_ = 4;
    int minY_ = 0, maxY_ = 0, nextY_ = 0;
    std::uint64_t tableAt_ = 0, position_ = 0;
    std::vector<std::uint64_t> chunkOffsets_;
    std::vector<std::size_t> fileBytes_; // bytes a sample of each channel takes in the file
    std::vector<std::vector<unsigned char>> chunks_; // one a line of the block, reused
    // As many Scratch as lines were encoded at once (a block of one line needs one, however many
    // threads there are): a line of a holdout's result can take 30 MB and more.
    std::vector<std::unique_ptr<Scratch>> idle_;
    std::mutex idleMutex_;
    bool closed_ = false;
};

} // namespace deep::detail
