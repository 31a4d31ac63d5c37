// Internal: what reading and writing deep OpenEXR parts share (exr_io.cpp, deep_row_reader.cpp,
// deep_row_writer.cpp): the channel plan of a part, the checks against ReadLimits made before
// anything is allocated, and the frame buffers OpenEXR's deep writer takes.
#pragma once

#include "exr_core_reader.h"

#include <deep/deep_image.h>
#include <deep/deep_state.h>
#include <deep/exr_io.h>

#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfCompression.h>
#include <OpenEXR/ImfDeepFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfMultiPartInputFile.h>
#include <OpenEXR/ImfPixelType.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

namespace deep::detail {

constexpr const char* kMaskNew1 = "deepabuf.sp1";
constexpr const char* kMaskNew2 = "deepabuf.sp2";
constexpr const char* kFlagsNew = "deepmeta.flags";
constexpr const char* kMaskOld1 = "spmask.1";
constexpr const char* kMaskOld2 = "spmask.2";
constexpr const char* kFlagsOld3 = "spmask.3";
constexpr const char* kFlagsOldNamed = "spmask.flags";

/// Rows per band of a write: bounds the per-slice pointer tables to rows * width entries.
constexpr int kBandRows = 64;

/// `threads`, or the number of cores when it is 0.
int resolveThreads(int threads);
/// Sets OpenEXR's global thread pool to resolveThreads(threads) workers (thread-safe).
void useExrThreads(int threads);
/// "path: part N: ", the prefix of every error about a part.
std::string partLabel(const std::string& path, int part);

/// The mask and flag channels a part has, and the ordinary channels.
struct ChannelPlan {
    std::string mask1, mask2, flags; // empty when absent
    Imf::PixelType flagsType = Imf::FLOAT;
    bool hasZ = false, hasZBack = false;
    Imf::PixelType zType = Imf::FLOAT, zBackType = Imf::FLOAT;
    std::vector<Channel> channels;
};
ChannelPlan planChannels(const Imf::ChannelList& list, const std::string& label);

/// One per-sample destination: OpenEXR wants, per pixel, a pointer to that pixel's first sample.
struct SliceTarget {
    std::string name;
    Imf::PixelType type; // type in memory
    char* base;          // first sample of the image
    std::size_t stride;  // bytes between samples
};
/// Depth and the ordinary channels; the writer adds the mask and flag channels itself.
std::vector<SliceTarget> sliceTargets(DeepImage& image, const ChannelPlan& plan);

/// Builds a frame buffer covering rows [y0, y1] of the image's data window, pointing into it.
class BandBuffer {
public:
    BandBuffer(const DeepImage& image, std::uint32_t* counts, std::size_t targets)
        : image_(image), counts_(counts), pointers_(targets) {}
    Imf::DeepFrameBuffer make(int y0, int y1, const std::vector<SliceTarget>& targets);

private:
    const DeepImage& image_;
    std::uint32_t* counts_;
    std::vector<std::vector<char*>> pointers_;
};

struct OpenPart {
    int index = 0;
    Imf::Header header;
    bool tiled = false;
};
/// The part ReadOptions name (by name, else by index); throws Error unless it is deep.
OpenPart selectPart(Imf::MultiPartInputFile& file, const std::string& path, const ReadOptions& o);

/// Throws Error (with `label`) when the window is empty or over the limits.
void checkWindow(const Box2i& dw, const ReadLimits& limits, const std::string& label);
/// Throws Error (with `label`) when a pixel, the total or (with `bytes`) the bytes they need are
/// over the limits.
void checkCounts(const std::uint32_t* counts, std::size_t pixels, const ChannelPlan& plan,
                 const ReadLimits& limits, const std::string& label, bool bytes = true);
/// Throws Error (with `label`) when `samples` of `pixels` would need more than limits.maxBytes in
/// memory; `what` names them ("the part's", "rows 0 to 9's").
void checkBytes(std::uint64_t samples, std::size_t pixels, const ChannelPlan& plan,
                const ReadLimits& limits, const std::string& label, const std::string& what);
/// Flags read as floats become integer bits; values that are not integers in [0, 65535] become 0
/// and are counted in `bad`.
void fixUpFlags(DeepImage& image, Imf::PixelType type, std::size_t& bad);
/// Where each file channel (in OpenEXRCore's order) lands in the image.
std::vector<SampleTarget> coreTargets(DeepImage& image, const ChannelPlan& plan,
                                      const std::vector<CoreChannel>& file,
                                      std::size_t headerChannels, const std::string& label);

struct FreeDeleter {
    void operator()(std::uint32_t* p) const { std::free(p); }
};
/// Sample counts for `pixels` pixels, not zeroed (huge pages for a large buffer).
std::unique_ptr<std::uint32_t[], FreeDeleter> countBuffer(std::size_t pixels);

DeepState stateFromHeader(const Imf::Header& h);
Imf::Compression exrCompression(Compression c);
/// Any sample with zBack != zFront (NaN equal to NaN).
bool anyVolume(const DeepImage& image);
/// Removes an attribute without OpenEXR 3.1's leak (Imf::Header::erase does not delete it).
void eraseAttribute(Imf::Header& header, const char* name);

} // namespace deep::detail
