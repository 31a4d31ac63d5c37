// The peers libdeep's deep EXR I/O is measured against: OpenEXR's own C++ loop, OpenImageIO,
// and two floors (read + decompress every chunk through OpenEXRCore without unpacking; read raw
// chunks + zlib alone). Each reader returns the part's total sample count.
#pragma once

#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfPixelType.h>
#include <OpenImageIO/deepdata.h>
#include <OpenImageIO/imageio.h>

#include <cstdint>
#include <string>
#include <vector>

namespace bench {

/// What the throughput counters are computed from.
struct FileStats {
    bool tiled = false;
    int width = 0, height = 0;
    std::uint64_t samples = 0;
    /// Decompressed bytes of every chunk: sample data plus the 4-byte-a-pixel count table.
    std::uint64_t decodedBytes = 0;
    int chunks = 0;
};
FileStats fileStats(const std::string& path);
bool isDeepTiled(const std::string& path);

/// Sets every thread knob a peer reads: OpenEXR's global pool (1 means no pool: the calling
/// thread decodes), OpenImageIO's "threads" and "exr_threads".
void usePeerThreads(int threads);
int allThreads();

// --- Readers ---
/// Imf::DeepScanLineInputFile / DeepTiledInputFile: counts for the whole window, one contiguous
/// array per channel plus a per-pixel pointer table, one readPixels / readTiles call. HALF and
/// FLOAT channels are read as FLOAT, UINT as UINT (what libdeep holds).
std::uint64_t readOpenExrLoop(const std::string& path, bool tiled, int threads);
/// ImageInput::read_native_deep_image into a DeepData (channels in their file types).
std::uint64_t readOiio(const std::string& path, int threads);
/// OpenEXRCore: read and decompress (zlib + predictor + interleave) the count table and the
/// sample data of every chunk, no unpacking; chunks in parallel on oneTBB.
std::uint64_t decodeCore(const std::string& path, int threads);
/// Raw chunks read through OpenEXRCore, then zlib uncompress() of count table and data only.
std::uint64_t decodeZlib(const std::string& path, int threads);

// --- Writers (inputs prepared outside the timed loop) ---
struct ExrNative {
    Imf::Header header;
    bool tiled = false;
    std::vector<unsigned int> counts; // row by row over the data window
    struct Chan {
        std::string name;
        Imf::PixelType type;
        std::size_t size; // bytes a sample
        std::vector<char> data;
    };
    std::vector<Chan> channels;
};
/// The part in its file types, read with OpenEXR's loop.
ExrNative loadExrNative(const std::string& path);
/// DeepScanLineOutputFile / DeepTiledOutputFile, ZIPS, one writePixels / writeTiles call.
void writeOpenExrLoop(const ExrNative& image, const std::string& out, int threads);

struct OiioDeep {
    OIIO::ImageSpec spec;
    OIIO::DeepData data;
};
OiioDeep loadOiio(const std::string& path);
/// ImageOutput::write_deep_image, ZIPS.
void writeOiio(const OiioDeep& image, const std::string& out, int threads);

} // namespace bench
