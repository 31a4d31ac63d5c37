// Reading and writing flat (non-deep) OpenEXR images, such as the result of flatten(), through
// OpenEXR. Every failure throws Error with "path: reason".
#pragma once

#include <deep/flat_image.h>

#include <cstdint>
#include <string>
#include <vector>

namespace deep {

/// Guards against hostile or damaged files: checked before the planes are allocated.
struct FlatReadLimits {
    std::uint64_t maxPixels = 1ull << 30; ///< data window area
    std::uint64_t maxValues = 1ull << 32; ///< data window area times channel count
};

struct FlatReadOptions {
    FlatReadLimits limits;
};

/// OpenEXR's flat compressions. Lossy: Pxr24 on float channels (24-bit floats); B44, B44a, Dwaa
/// and Dwab on half channels.
enum class FlatCompression { None, Rle, Zips, Zip, Piz, Pxr24, B44, B44a, Dwaa, Dwab };

struct FlatWriteOptions {
    FlatCompression compression = FlatCompression::Zip;
    bool half = false; ///< half channels instead of float; a channel named "Z" stays float
    /// Threads compressing scanline blocks (OpenEXR's pool; the file's bytes do not depend on
    /// it): 0 = one a core, 1 = the calling thread only.
    int threads = 0;
};

/// True when `path` is a regular file starting with the OpenEXR magic number (deep or flat).
bool isExrFile(const std::string& path);

/// Reads part 0 of a flat EXR (scanline or tiled): every channel as a float plane, with the data
/// and display windows. Planes come in OpenImageIO's order: by layer (the name up to its last
/// dot), then R, G, B, A, Z (and their long names) first within a layer, then by name. Half and
/// float values are exact; UINT values are scaled so that 2^32 - 1 is 1, as OpenImageIO does.
/// Refused: a missing file, anything but a regular file, a file that is not OpenEXR, a deep
/// part, sub-sampled channels, a damaged file (missing chunks, or a header claiming more pixels
/// than the file can hold) and an image over `options.limits`.
FlatImage readFlatImage(const std::string& path, const FlatReadOptions& options = {});

/// Writes `image` as a single-part scanline EXR at `path` (overwriting it) with both windows and
/// every channel by name (OpenEXR stores them sorted by name). A write failure, a full disk
/// included, is reported. Callers that must not lose data write to a temporary name and rename.
void writeFlatImage(const std::string& path, const FlatImage& image,
                    const FlatWriteOptions& options = {});

/// An all-zero image of that layout, for readers of other formats that apply the same limits.
/// Throws Error naming `path` when it is over `limits` or memory runs out.
FlatImage allocateFlatImage(const std::string& path, const Box2i& dataWindow,
                            const Box2i& displayWindow, std::vector<std::string> channelNames,
                            const FlatReadLimits& limits = {});

} // namespace deep
