// Reading and writing deep OpenEXR files, with the subpixel-mask extension.
//
// Mask channels: `deepabuf.sp1` (bits 0..31) and `deepabuf.sp2` (bits 32..63) hold raw bits in
// FLOAT (or UINT) channels; `deepmeta.flags` holds the flag bits as an integer-valued float. The
// older names `spmask.1`, `spmask.2` and `spmask.3` / `spmask.flags` (HALF flags) are read too.
// The bits are moved with memcpy, never through float arithmetic, so NaN and denormal patterns
// survive. A file without these channels reads as mask 0, flags 0 (legacy samples).
#pragma once

#include <deep/deep_image.h>

#include <cstdint>
#include <string>
#include <vector>

namespace deep {

/// Guards against hostile or damaged files: checked before anything is allocated.
struct ReadLimits {
    std::uint64_t maxSamplesPerPixel = 1u << 20; ///< a pixel claiming more is refused
    std::uint64_t maxTotalSamples = 1ull << 31;  ///< samples in the whole part
    std::uint64_t maxBytes = 16ull << 30;        ///< decoded sample data plus 12 bytes a
                                                 ///< pixel (its count and offset), bytes
    std::uint64_t maxPixels = 1ull << 30;        ///< data window area
};

struct ReadOptions {
    int part = 0;         ///< part index, used when partName is empty
    std::string partName; ///< part by name (the `name` attribute), overrides `part`
    ReadLimits limits;
    int threads = 0; ///< decoding threads; 0 = all cores
};

/// One part of a file, as exrdeepinfo lists it.
struct PartInfo {
    int index = 0;
    std::string name;
    std::string type; ///< "deepscanline", "deeptile", "scanlineimage", "tiledimage"
    bool deep = false;
};

/// Throws Error naming `path` when it exists but is not a regular file (a folder, a pipe, a
/// socket or a device: opening a pipe would wait for a writer for ever). Every reader calls it.
void requireRegularFile(const std::string& path);

/// The role a channel of the file `image` was read from plays there: toString(ChannelRole) for the
/// image's own channels, else "depth" (Z), "depth-back" (ZBack), "mask-low", "mask-high" (the
/// two halves of the subpixel mask, new or old names) or "flags".
const char* fileChannelRole(const DeepImage& image, const std::string& name);

/// The parts of a file. Throws Error naming the file when it is not a readable OpenEXR file.
std::vector<PartInfo> listParts(const std::string& path);

/// Reads one deep part (scanline or tiled, level 0 of a tiled part). Throws Error with
/// "path: part N: reason" on any failure: not an EXR, not deep, damaged, over a limit.
DeepImage readDeepImage(const std::string& path, const ReadOptions& options = {});

/// Only the per-pixel sample counts and the header of a part (cheap: no sample data is decoded).
struct DeepCounts {
    Box2i dataWindow, displayWindow;
    std::vector<std::uint32_t> counts; ///< row by row over the data window
    Imf::Header header;
};
DeepCounts readSampleCounts(const std::string& path, const ReadOptions& options = {});

enum class Compression { None, Rle, Zips };
const char* toString(Compression c);
/// Parses "none", "rle", "zips"; throws Error otherwise.
Compression parseCompression(const std::string& name);

struct WriteOptions {
    Compression compression = Compression::Zips;
    bool keepCompression =
        false;          ///< reuse the compression recorded in image.header() when deep-legal
    bool tiled = false; ///< deep tiled instead of deep scanline
    int tileWidth = 64, tileHeight = 64;
    bool writeMasks = false; ///< write mask and flag channels even when !image.hasMasks()
    /// zlib level of ZIPS compression, 1 (fastest) to 9 (smallest); -1 = OpenEXR's default.
    /// Measured in docs/streaming.md: the deep writer spends most of its time in zlib.
    int zipLevel = -1;
    int threads = 0;         ///< encoding threads; 0 = all cores
};

/// Writes the image as a single-part deep file at `path` (overwriting it). Callers that must not
/// lose data write to a temporary name in the target folder and rename it into place.
void writeDeepImage(const std::string& path, const DeepImage& image,
                    const WriteOptions& options = {});

} // namespace deep
