// Internal: what reading and writing deep OpenEXR parts share (exr_io.cpp, deep_row_reader.cpp,
// deep_row_writer.cpp): the channel plan of a part, the limits checks, and the frame buffers
// OpenEXR's writer takes.
#include "exr_plan.h"

#include <deep/error.h>

#include <OpenEXR/ImfDeepImageStateAttribute.h>
#include <OpenEXR/ImfPartType.h>
#include <OpenEXR/ImfThreading.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <thread>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace deep::detail {

int resolveThreads(int threads) {
    if (threads > 0) return threads;
    unsigned n = std::thread::hardware_concurrency();
    return n ? int(n) : 1;
}

void useExrThreads(int threads) {
    static std::mutex m;
    std::lock_guard<std::mutex> lock(m);
    const int n = resolveThreads(threads);
    if (Imf::globalThreadCount() != n) Imf::setGlobalThreadCount(n);
}

std::string partLabel(const std::string& path, int part) {
    return path + ": part " + std::to_string(part) + ": ";
}

bool isRawBitsType(Imf::PixelType t) {
    return t == Imf::FLOAT || t == Imf::UINT;
}

ChannelPlan planChannels(const Imf::ChannelList& list, const std::string& label) {
    ChannelPlan plan;
    auto has = [&](const char* n) { return list.findChannel(n) != nullptr; };
    auto type = [&](const char* n) { return list.findChannel(n)->type; };
    // Prefer the OpenDCX 2.x names; fall back to the older spmask names. A mask channel that
    // cannot hold raw bits (HALF) is not a mask: it is carried through as an ordinary channel.
    if (has(kMaskNew1) && has(kMaskNew2) && isRawBitsType(type(kMaskNew1)) &&
        isRawBitsType(type(kMaskNew2))) {
        plan.mask1 = kMaskNew1;
        plan.mask2 = kMaskNew2;
    } else if (has(kMaskOld1) && has(kMaskOld2) && isRawBitsType(type(kMaskOld1)) &&
               isRawBitsType(type(kMaskOld2))) {
        plan.mask1 = kMaskOld1;
        plan.mask2 = kMaskOld2;
    }
    for (const char* f : {kFlagsNew, kFlagsOld3, kFlagsOldNamed}) {
        if (has(f) && type(f) != Imf::UINT) {
            plan.flags = f;
            plan.flagsType = type(f);
            break;
        }
        if (has(f) && type(f) == Imf::UINT) {
            plan.flags = f;
            plan.flagsType = Imf::UINT;
            break;
        }
    }
    for (auto it = list.begin(); it != list.end(); ++it) {
        const std::string name = it.name();
        const Imf::Channel& ch = it.channel();
        if (ch.xSampling != 1 || ch.ySampling != 1)
            throw Error(label + "channel " + name +
                        " is subsampled, which deep images do not allow");
        if (ch.type != Imf::UINT && ch.type != Imf::HALF && ch.type != Imf::FLOAT)
            throw Error(label + "channel " + name + " has an unknown pixel type");
        if (name == plan.mask1 || name == plan.mask2 || name == plan.flags) continue;
        if (name == "Z" && ch.type != Imf::UINT) {
            plan.hasZ = true;
            plan.zType = ch.type;
            continue;
        }
        if (name == "ZBack" && ch.type != Imf::UINT) {
            plan.hasZBack = true;
            plan.zBackType = ch.type;
            continue;
        }
        Channel c;
        c.name = name;
        c.type = ChannelType(int(ch.type));
        plan.channels.push_back(c);
    }
    return plan;
}

// Depth and the ordinary channels; the writer adds the mask and flag channels itself.
std::vector<SliceTarget> sliceTargets(DeepImage& image, const ChannelPlan& plan) {
    std::vector<SliceTarget> t;
    if (plan.hasZ) t.push_back({"Z", Imf::FLOAT, reinterpret_cast<char*>(image.zFront()), 4});
    if (plan.hasZBack)
        t.push_back({"ZBack", Imf::FLOAT, reinterpret_cast<char*>(image.zBack()), 4});
    for (int c = 0; c < image.channelCount(); ++c) {
        const Channel& ch = image.channels()[std::size_t(c)];
        if (ch.type == ChannelType::Uint)
            t.push_back({ch.name, Imf::UINT, reinterpret_cast<char*>(image.uintData(c)), 4});
        else
            t.push_back({ch.name, Imf::FLOAT, reinterpret_cast<char*>(image.channelData(c)), 4});
    }
    return t;
}

Imf::DeepFrameBuffer BandBuffer::make(int y0, int y1, const std::vector<SliceTarget>& targets) {
    const Box2i& dw = image_.dataWindow();
    const std::ptrdiff_t w = image_.width();
    const std::size_t rows = std::size_t(y1 - y0 + 1);
    Imf::DeepFrameBuffer fb;
    // OpenEXR addresses slices as base + x * xStride + y * yStride with absolute x and y.
    const std::ptrdiff_t countShift = -(std::ptrdiff_t(dw.min.x) + std::ptrdiff_t(dw.min.y) * w);
    fb.insertSampleCountSlice(Imf::Slice(Imf::UINT, reinterpret_cast<char*>(counts_ + countShift),
                                         sizeof(std::uint32_t),
                                         sizeof(std::uint32_t) * std::size_t(w)));
    const std::size_t firstPixel = std::size_t(y0 - dw.min.y) * std::size_t(w);
    for (std::size_t s = 0; s < targets.size(); ++s) {
        auto& ptrs = pointers_[s];
        ptrs.resize(rows * std::size_t(w));
        for (std::size_t i = 0; i < ptrs.size(); ++i)
            ptrs[i] = targets[s].base + image_.sampleOffset(firstPixel + i) * targets[s].stride;
        const std::ptrdiff_t shift = -(std::ptrdiff_t(dw.min.x) + std::ptrdiff_t(y0) * w);
        fb.insert(targets[s].name,
                  Imf::DeepSlice(targets[s].type, reinterpret_cast<char*>(ptrs.data() + shift),
                                 sizeof(char*), sizeof(char*) * std::size_t(w), targets[s].stride));
    }
    return fb;
}

OpenPart selectPart(Imf::MultiPartInputFile& file, const std::string& path, const ReadOptions& o) {
    OpenPart p;
    if (!o.partName.empty()) {
        p.index = -1;
        for (int i = 0; i < file.parts(); ++i)
            if (file.header(i).hasName() && file.header(i).name() == o.partName) p.index = i;
        if (p.index < 0) throw Error(path + ": no part named '" + o.partName + "'");
    } else {
        p.index = o.part;
        if (p.index < 0 || p.index >= file.parts())
            throw Error(path + ": no part " + std::to_string(p.index) + " (the file has " +
                        std::to_string(file.parts()) + ")");
    }
    p.header = file.header(p.index);
    const std::string type = p.header.hasType() ? p.header.type() : std::string();
    if (type == Imf::DEEPSCANLINE)
        p.tiled = false;
    else if (type == Imf::DEEPTILE)
        p.tiled = true;
    else
        throw Error(partLabel(path, p.index) + "not a deep image (type " +
                    (type.empty() ? std::string("flat") : type) + ")");
    return p;
}

// Bytes a pixel costs while reading, whatever its samples: its count (4) and its offset (8).
constexpr std::uint64_t kBytesPerPixel = 4 + 8;

void checkWindow(const Box2i& dw, const ReadLimits& limits, const std::string& label) {
    if (dw.isEmpty()) throw Error(label + "empty data window");
    const std::int64_t w = std::int64_t(dw.max.x) - dw.min.x + 1;
    const std::int64_t h = std::int64_t(dw.max.y) - dw.min.y + 1;
    if (w <= 0 || h <= 0 || std::uint64_t(w) * std::uint64_t(h) > limits.maxPixels)
        throw Error(label + "data window of " + std::to_string(w) + "x" + std::to_string(h) +
                    " pixels is over the limit of " + std::to_string(limits.maxPixels) + " pixels");
    const std::uint64_t pixels = std::uint64_t(w) * std::uint64_t(h);
    if (pixels > limits.maxBytes / kBytesPerPixel)
        throw Error(label + "data window of " + std::to_string(w) + "x" + std::to_string(h) +
                    " pixels needs " + std::to_string(pixels * kBytesPerPixel) +
                    " bytes of sample counts and offsets, over the limit of " +
                    std::to_string(limits.maxBytes) + " bytes");
}

void checkBytes(std::uint64_t total, std::size_t pixels, const ChannelPlan& plan,
                const ReadLimits& limits, const std::string& label, const std::string& what) {
    // Z, ZBack, mask (8), flags and 4 bytes a channel, all held in memory whatever the file has,
    // besides each pixel's count and offset (checkWindow made sure those fit).
    const std::uint64_t perSample = 4 + 4 + 8 + 4 + 4 * plan.channels.size();
    const std::uint64_t pixelBytes = std::uint64_t(pixels) * kBytesPerPixel;
    if (total > (limits.maxBytes - pixelBytes) / perSample) // not total * perSample: overflow
        throw Error(label + what + " " + std::to_string(total) + " samples need " +
                    std::to_string(total * perSample + pixelBytes) +
                    " bytes with the counts of its " + std::to_string(pixels) +
                    " pixels, over the limit of " + std::to_string(limits.maxBytes) + " bytes");
}

void checkCounts(const std::uint32_t* counts, std::size_t pixels, const ChannelPlan& plan,
                 const ReadLimits& limits, const std::string& label, bool bytes) {
    std::uint64_t total = 0;
    for (std::size_t p = 0; p < pixels; ++p) {
        if (counts[p] > limits.maxSamplesPerPixel)
            throw Error(label + "a pixel claims " + std::to_string(counts[p]) +
                        " samples, over the limit of " + std::to_string(limits.maxSamplesPerPixel));
        total += counts[p];
    }
    if (total > limits.maxTotalSamples)
        throw Error(label + "the part claims " + std::to_string(total) +
                    " samples, over the limit of " + std::to_string(limits.maxTotalSamples));
    if (bytes) checkBytes(total, pixels, plan, limits, label, "the part's");
}

void fixUpFlags(DeepImage& image, Imf::PixelType type, std::size_t& bad) {
    if (type == Imf::UINT) return; // already integer bits
    Flags* f = image.flags();
    std::size_t rejected = 0;
    for (std::size_t i = 0, n = image.sampleCount(); i < n; ++i) {
        float v;
        std::memcpy(&v, &f[i], sizeof v);
        // Flags are integer-valued floats read with floor (truncation, for v in [0, 65536));
        // anything else is damage. Branch-free, so that the loop vectorises.
        const bool ok = v >= 0.0f && v < 65536.0f;
        rejected += !ok;
        f[i] = Flags(std::int32_t(ok ? v : 0.0f));
    }
    bad += rejected;
}

// Where each file channel (in OpenEXRCore's order) lands in the image.
std::vector<SampleTarget> coreTargets(DeepImage& image, const ChannelPlan& plan,
                                      const std::vector<CoreChannel>& file,
                                      std::size_t headerChannels, const std::string& label) {
    using T = CoreChannelType;
    if (file.size() != headerChannels)
        throw Error(label + "OpenEXR and OpenEXRCore read different channel lists");
    std::vector<SampleTarget> targets;
    char* masks = reinterpret_cast<char*>(image.masks());
    for (const CoreChannel& fc : file) {
        const std::string& n = fc.name;
        const bool raw = fc.type != T::Half;
        if (!plan.mask1.empty() && n == plan.mask1 && raw)
            targets.push_back({masks, 8});
        else if (!plan.mask2.empty() && n == plan.mask2 && raw)
            targets.push_back({masks + 4, 8});
        else if (!plan.flags.empty() && n == plan.flags)
            targets.push_back({reinterpret_cast<char*>(image.flags()), 4});
        else if (plan.hasZ && n == "Z" && fc.type != T::Uint)
            targets.push_back({reinterpret_cast<char*>(image.zFront()), 4});
        else if (plan.hasZBack && n == "ZBack" && fc.type != T::Uint)
            targets.push_back({reinterpret_cast<char*>(image.zBack()), 4});
        else {
            const int c = image.findChannel(n);
            const bool isUint =
                c >= 0 && image.channels()[std::size_t(c)].type == ChannelType::Uint;
            if (c < 0 || isUint != (fc.type == T::Uint))
                throw Error(label + "OpenEXR and OpenEXRCore disagree about channel " + n);
            targets.push_back({isUint ? reinterpret_cast<char*>(image.uintData(c))
                                      : reinterpret_cast<char*>(image.channelData(c)),
                               4});
        }
    }
    return targets;
}

// Sample counts for the whole window, not zeroed. A large buffer asks for transparent huge pages:
// on some virtual machines first-touch page faults cost more than decoding a sparse image.
std::unique_ptr<std::uint32_t[], FreeDeleter> countBuffer(std::size_t pixels) {
    const std::size_t bytes = std::max<std::size_t>(pixels * sizeof(std::uint32_t), 1);
    void* p = nullptr;
#if defined(__linux__) && defined(MADV_HUGEPAGE)
    constexpr std::size_t kHuge = std::size_t(2) << 20;
    if (bytes >= 2 * kHuge) {
        const std::size_t rounded = (bytes + kHuge - 1) / kHuge * kHuge;
        p = std::aligned_alloc(kHuge, rounded);
        if (p) madvise(p, rounded, MADV_HUGEPAGE);
    }
#endif
    if (!p) p = std::malloc(bytes);
    if (!p) throw std::bad_alloc();
    return std::unique_ptr<std::uint32_t[], FreeDeleter>(static_cast<std::uint32_t*>(p));
}

DeepState stateFromHeader(const Imf::Header& h) {
    const auto* a = h.findTypedAttribute<Imf::DeepImageStateAttribute>("deepImageState");
    if (!a) return DeepState::Messy;
    const int v = int(a->value());
    return v >= 0 && v <= 3 ? DeepState(v) : DeepState::Messy;
}

Imf::Compression exrCompression(Compression c) {
    switch (c) {
    case Compression::None:
        return Imf::NO_COMPRESSION;
    case Compression::Rle:
        return Imf::RLE_COMPRESSION;
    case Compression::Zips:
        return Imf::ZIPS_COMPRESSION;
    }
    return Imf::ZIPS_COMPRESSION;
}

bool anyVolume(const DeepImage& image) {
    const float* zf = image.zFront();
    const float* zb = image.zBack();
    for (std::size_t i = 0, n = image.sampleCount(); i < n; ++i)
        if (!(zb[i] == zf[i]) && !(std::isnan(zb[i]) && std::isnan(zf[i]))) return true;
    return false;
}

// Imf::Header::erase in OpenEXR 3.1 removes the attribute from its map without deleting it (a
// leak LeakSanitizer reports on every write): rebuild the header without it instead.
void eraseAttribute(Imf::Header& header, const char* name) {
    if (header.find(name) == header.end()) return;
    Imf::Header rebuilt;
    for (auto it = header.begin(); it != header.end(); ++it)
        if (std::strcmp(it.name(), name) != 0) rebuilt.insert(it.name(), it.attribute());
    header = rebuilt;
}

} // namespace deep::detail
