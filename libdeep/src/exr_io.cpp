// Deep OpenEXR reading and writing. Headers come from OpenEXR's C++ API; pixel data is read
// through OpenEXRCore (exr_core_reader.h), chunks in parallel, straight into the SoA arrays.
// Writing goes through the C++ API band by band, so the pointer tables OpenEXR needs stay small,
// with OpenEXR's thread pool encoding the lines of a band.
#include "exr_core_reader.h"
#include "exr_prescan.h"
#include "op_support.h"

#include <deep/deep_state.h>
#include <deep/error.h>
#include <deep/exr_io.h>

#include <Imath/half.h>
#include <OpenEXR/IexBaseExc.h>
#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfCompressionAttribute.h>
#include <OpenEXR/ImfDeepFrameBuffer.h>
#include <OpenEXR/ImfDeepImageStateAttribute.h>
#include <OpenEXR/ImfDeepScanLineOutputFile.h>
#include <OpenEXR/ImfDeepTiledOutputFile.h>
#include <OpenEXR/ImfMultiPartInputFile.h>
#include <OpenEXR/ImfPartType.h>
#include <OpenEXR/ImfThreading.h>
#include <OpenEXR/ImfTileDescriptionAttribute.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <memory>
#include <mutex>
#include <thread>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace deep {

void requireRegularFile(const std::string& path) {
    // A folder, a pipe or a device is not a file OpenEXR can read (it seeks), and opening a pipe
    // would wait for a writer for ever.
    std::error_code ec;
    const std::filesystem::file_status st = std::filesystem::status(path, ec);
    if (!ec && std::filesystem::exists(st) && !std::filesystem::is_regular_file(st))
        throw Error(path + ": not a regular file (" +
                    (std::filesystem::is_directory(st) ? "a folder" : "a pipe, socket or device") +
                    ")");
}

namespace {

constexpr const char* kMaskNew1 = "deepabuf.sp1";
constexpr const char* kMaskNew2 = "deepabuf.sp2";
constexpr const char* kFlagsNew = "deepmeta.flags";
constexpr const char* kMaskOld1 = "spmask.1";
constexpr const char* kMaskOld2 = "spmask.2";
constexpr const char* kFlagsOld3 = "spmask.3";
constexpr const char* kFlagsOldNamed = "spmask.flags";

// Rows per band: bounds the per-slice pointer tables to rows * width entries.
constexpr int kBandRows = 64;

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

// The mask and flag channels a part has, and the ordinary channels.
struct ChannelPlan {
    std::string mask1, mask2, flags; // empty when absent
    Imf::PixelType flagsType = Imf::FLOAT;
    bool hasZ = false, hasZBack = false;
    Imf::PixelType zType = Imf::FLOAT, zBackType = Imf::FLOAT;
    std::vector<Channel> channels;
};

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

// One per-sample destination: OpenEXR wants, per pixel, a pointer to that pixel's first sample.
struct SliceTarget {
    std::string name;
    Imf::PixelType type; // type in memory
    char* base;          // first sample of the image
    std::size_t stride;  // bytes between samples
};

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

// Builds a frame buffer covering rows [y0, y1] of the data window, pointing into the image.
class BandBuffer {
public:
    BandBuffer(const DeepImage& image, std::uint32_t* counts, std::size_t targets)
        : image_(image), counts_(counts), pointers_(targets) {}

    Imf::DeepFrameBuffer make(int y0, int y1, const std::vector<SliceTarget>& targets) {
        const Box2i& dw = image_.dataWindow();
        const std::ptrdiff_t w = image_.width();
        const std::size_t rows = std::size_t(y1 - y0 + 1);
        Imf::DeepFrameBuffer fb;
        // OpenEXR addresses slices as base + x * xStride + y * yStride with absolute x and y.
        const std::ptrdiff_t countShift =
            -(std::ptrdiff_t(dw.min.x) + std::ptrdiff_t(dw.min.y) * w);
        fb.insertSampleCountSlice(
            Imf::Slice(Imf::UINT, reinterpret_cast<char*>(counts_ + countShift),
                       sizeof(std::uint32_t), sizeof(std::uint32_t) * std::size_t(w)));
        const std::size_t firstPixel = std::size_t(y0 - dw.min.y) * std::size_t(w);
        for (std::size_t s = 0; s < targets.size(); ++s) {
            auto& ptrs = pointers_[s];
            ptrs.resize(rows * std::size_t(w));
            for (std::size_t i = 0; i < ptrs.size(); ++i)
                ptrs[i] = targets[s].base + image_.sampleOffset(firstPixel + i) * targets[s].stride;
            const std::ptrdiff_t shift = -(std::ptrdiff_t(dw.min.x) + std::ptrdiff_t(y0) * w);
            fb.insert(targets[s].name,
                      Imf::DeepSlice(targets[s].type, reinterpret_cast<char*>(ptrs.data() + shift),
                                     sizeof(char*), sizeof(char*) * std::size_t(w),
                                     targets[s].stride));
        }
        return fb;
    }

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

void checkCounts(const std::uint32_t* counts, std::size_t pixels, const ChannelPlan& plan,
                 const ReadLimits& limits, const std::string& label) {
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
    // Z, ZBack, mask (8), flags and 4 bytes a channel, all held in memory whatever the file has,
    // besides each pixel's count and offset (checkWindow made sure those fit).
    const std::uint64_t perSample = 4 + 4 + 8 + 4 + 4 * plan.channels.size();
    const std::uint64_t pixelBytes = std::uint64_t(pixels) * kBytesPerPixel;
    if (total > (limits.maxBytes - pixelBytes) / perSample) // not total * perSample: overflow
        throw Error(label + "the part's " + std::to_string(total) + " samples need " +
                    std::to_string(total * perSample + pixelBytes) +
                    " bytes with the counts of its " + std::to_string(pixels) +
                    " pixels, over the limit of " + std::to_string(limits.maxBytes) + " bytes");
}

void fixUpFlags(DeepImage& image, Imf::PixelType type, std::size_t& bad) {
    Flags* f = image.flags();
    for (std::size_t i = 0, n = image.sampleCount(); i < n; ++i) {
        if (type == Imf::UINT) continue; // already integer bits
        float v;
        std::memcpy(&v, &f[i], sizeof v);
        // Flags are integer-valued floats read with floor; anything else is damage.
        if (!(v >= 0.0f && v < 65536.0f)) {
            ++bad;
            f[i] = 0;
        } else
            f[i] = Flags(std::floor(v));
    }
}

// Where each file channel (in OpenEXRCore's order) lands in the image.
std::vector<detail::SampleTarget> coreTargets(DeepImage& image, const ChannelPlan& plan,
                                              const std::vector<detail::CoreChannel>& file,
                                              std::size_t headerChannels,
                                              const std::string& label) {
    using T = detail::CoreChannelType;
    if (file.size() != headerChannels)
        throw Error(label + "OpenEXR and OpenEXRCore read different channel lists");
    std::vector<detail::SampleTarget> targets;
    char* masks = reinterpret_cast<char*>(image.masks());
    for (const detail::CoreChannel& fc : file) {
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
struct FreeDeleter {
    void operator()(std::uint32_t* p) const { std::free(p); }
};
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

} // namespace

const char* toString(Compression c) {
    switch (c) {
    case Compression::None:
        return "none";
    case Compression::Rle:
        return "rle";
    case Compression::Zips:
        return "zips";
    }
    return "?";
}

Compression parseCompression(const std::string& name) {
    if (name == "none") return Compression::None;
    if (name == "rle") return Compression::Rle;
    if (name == "zips") return Compression::Zips;
    throw Error("unknown deep compression '" + name + "' (deep files allow none, rle, zips)");
}

std::vector<PartInfo> listParts(const std::string& path) {
    try {
        useExrThreads(0);
        detail::prescanExrFile(path);
        Imf::MultiPartInputFile file(path.c_str());
        std::vector<PartInfo> parts;
        for (int i = 0; i < file.parts(); ++i) {
            const Imf::Header& h = file.header(i);
            PartInfo p;
            p.index = i;
            p.name = h.hasName() ? h.name() : std::string();
            p.type = h.hasType() ? h.type()
                                 : std::string(h.hasTileDescription() ? Imf::TILEDIMAGE
                                                                      : Imf::SCANLINEIMAGE);
            p.deep = Imf::isDeepData(p.type);
            parts.push_back(p);
        }
        return parts;
    } catch (const Error&) {
        throw;
    } catch (const std::exception& e) {
        throw Error(path + ": " + e.what());
    }
}

DeepCounts readSampleCounts(const std::string& path, const ReadOptions& options) {
    int partIndex = options.part;
    try {
        detail::prescanExrFile(path);
        Imf::MultiPartInputFile file(path.c_str(), 0);
        OpenPart part = selectPart(file, path, options);
        partIndex = part.index;
        const std::string label = partLabel(path, part.index);
        DeepCounts out;
        out.header = part.header;
        out.dataWindow = part.header.dataWindow();
        out.displayWindow = part.header.displayWindow();
        checkWindow(out.dataWindow, options.limits, label);
        detail::CoreDeepPart core(path, part.index, out.dataWindow, label);
        const Box2i& dw = out.dataWindow;
        out.counts.assign(std::size_t(std::int64_t(dw.max.x) - dw.min.x + 1) *
                              std::size_t(std::int64_t(dw.max.y) - dw.min.y + 1),
                          0);
        core.readCounts(out.counts.data(), resolveThreads(options.threads));
        return out;
    } catch (const Error&) {
        throw;
    } catch (const std::bad_alloc&) {
        throw Error(partLabel(path, partIndex) + "out of memory");
    } catch (const std::exception& e) {
        throw Error(partLabel(path, partIndex) + e.what());
    }
}

DeepImage readDeepImage(const std::string& path, const ReadOptions& options) {
    int partIndex = options.part;
    try {
        // The C++ API for the header only: no pixel data is read through it. Its claims are
        // checked against the file's size first (exr_prescan.h).
        detail::prescanExrFile(path);
        Imf::MultiPartInputFile file(path.c_str(), 0);
        OpenPart part = selectPart(file, path, options);
        partIndex = part.index;
        const std::string label = partLabel(path, part.index);
        const Imf::Header& header = part.header;
        const Box2i dw = header.dataWindow();
        checkWindow(dw, options.limits, label);
        ChannelPlan plan = planChannels(header.channels(), label);

        // Counts first, checked against the limits before anything else is allocated.
        detail::CoreDeepPart core(path, part.index, dw, label);
        const int threads = resolveThreads(options.threads);
        DeepImage image;
        {
            // Not zeroed: the chunks tile the window, and the threads decoding them touch the
            // pages first.
            const std::size_t pixels = std::size_t(std::int64_t(dw.max.x) - dw.min.x + 1) *
                                       std::size_t(std::int64_t(dw.max.y) - dw.min.y + 1);
            const auto counts = countBuffer(pixels);
            core.readCounts(counts.get(), threads);
            checkCounts(counts.get(), pixels, plan, options.limits, label);
            image = DeepImage(dw, header.displayWindow(), plan.channels);
            image.setSampleCounts(counts.get());
        }
        std::size_t headerChannels = 0;
        for (auto it = header.channels().begin(); it != header.channels().end(); ++it)
            ++headerChannels;
        core.readSamples(image.offsets().data(),
                         coreTargets(image, plan, core.channels(), headerChannels, label), threads);
        image.header() = header;
        image.setHasZ(plan.hasZ);
        image.setHasZBack(plan.hasZBack);
        image.setDepthType(ChannelType(int(plan.zType)));
        image.setHasMasks(!plan.mask1.empty() || !plan.flags.empty());
        image.setState(stateFromHeader(header));

        if (!plan.hasZBack)
            std::copy(image.zFront(), image.zFront() + image.sampleCount(), image.zBack());
        if (!plan.flags.empty()) {
            std::size_t bad = 0;
            fixUpFlags(image, plan.flagsType, bad);
            if (bad)
                logWarning(label + std::to_string(bad) +
                           " sample(s) had a flags value that is not "
                           "an integer in [0, 65535]; set to 0 (legacy volumetric)");
        }
        return image;
    } catch (const Error&) {
        throw;
    } catch (const std::bad_alloc&) {
        throw Error(partLabel(path, partIndex) + "out of memory");
    } catch (const std::exception& e) {
        throw Error(partLabel(path, partIndex) + e.what());
    }
}

namespace {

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

} // namespace

void writeDeepImage(const std::string& path, const DeepImage& image, const WriteOptions& options) {
    detail::failuresAsError(path + ": ", " while writing", [&] {
        if (image.pixelCount() == 0)
            throw Error(path + ": cannot write an image with an empty data window");
        useExrThreads(options.threads);
        Imf::Header header = image.header();
        header.dataWindow() = image.dataWindow();
        header.displayWindow() = image.displayWindow();
        header.setType(options.tiled ? Imf::DEEPTILE : Imf::DEEPSCANLINE);
        eraseAttribute(header, "chunkCount");
        Imf::Compression compression = exrCompression(options.compression);
        if (options.keepCompression) {
            const Imf::Compression c = image.header().compression();
            if (c == Imf::NO_COMPRESSION || c == Imf::RLE_COMPRESSION || c == Imf::ZIPS_COMPRESSION)
                compression = c;
        }
        header.compression() = compression;
        if (options.tiled) {
            header.setTileDescription(Imf::TileDescription(
                unsigned(options.tileWidth), unsigned(options.tileHeight), Imf::ONE_LEVEL));
            if (header.lineOrder() == Imf::DECREASING_Y) header.lineOrder() = Imf::INCREASING_Y;
        } else {
            eraseAttribute(header, "tiles");
            if (header.lineOrder() == Imf::RANDOM_Y) header.lineOrder() = Imf::INCREASING_Y;
        }
        // The state written is the one measured, so the attribute is never a false claim.
        header.insert("deepImageState", Imf::DeepImageStateAttribute(Imf::DeepImageState(int(
                                            measureState(image, {options.threads, {}}).state))));

        ChannelPlan plan;
        plan.hasZ = image.hasZ();
        plan.hasZBack = image.hasZ() && (image.hasZBack() || anyVolume(image));
        const bool masks = image.hasMasks() || options.writeMasks;
        if (!masks) {
            // Masks and flags in memory that hasMasks() says are not there: say so, they are lost.
            std::size_t held = 0;
            for (std::size_t k = 0; k < image.sampleCount(); ++k)
                held += (image.masks()[k] != kMaskEmpty && image.masks()[k] != kMaskFull) ||
                        image.flags()[k] != kFlagsNone;
            if (held)
                logWarning(
                    path + ": " + std::to_string(held) +
                    " sample(s) hold a subpixel mask or flags, but the image is marked legacy "
                    "(hasMasks() is false): written without them (set hasMasks or "
                    "WriteOptions::writeMasks)");
        }
        if (masks) {
            plan.mask1 = kMaskNew1;
            plan.mask2 = kMaskNew2;
            plan.flags = kFlagsNew;
        }
        Imf::ChannelList& list = header.channels();
        list = Imf::ChannelList();
        const Imf::PixelType zType = Imf::PixelType(int(image.depthType()));
        if (plan.hasZ) list.insert("Z", Imf::Channel(zType));
        if (plan.hasZBack) list.insert("ZBack", Imf::Channel(zType));
        for (const Channel& c : image.channels()) {
            if (c.name == "Z" || c.name == "ZBack" ||
                (masks && (c.name == kMaskNew1 || c.name == kMaskNew2 || c.name == kFlagsNew)))
                throw Error(path + ": channel " + c.name + " clashes with a reserved channel name");
            list.insert(c.name, Imf::Channel(Imf::PixelType(int(c.type))));
        }
        if (masks) {
            list.insert(kMaskNew1, Imf::Channel(Imf::FLOAT));
            list.insert(kMaskNew2, Imf::Channel(Imf::FLOAT));
            list.insert(kFlagsNew, Imf::Channel(Imf::FLOAT));
        }

        // The writer only reads through these pointers; OpenEXR's API is not const-correct.
        DeepImage& src = const_cast<DeepImage&>(image);
        std::vector<SliceTarget> targets = sliceTargets(src, plan);
        // Flags are written as integer-valued floats from a copy, never in place.
        std::vector<float> flagValues;
        if (masks) {
            char* m = reinterpret_cast<char*>(src.masks());
            targets.push_back({kMaskNew1, Imf::FLOAT, m, 8});
            targets.push_back({kMaskNew2, Imf::FLOAT, m + 4, 8});
            flagValues.resize(image.sampleCount());
            for (std::size_t i = 0; i < flagValues.size(); ++i)
                flagValues[i] = float(image.flags()[i]);
            targets.push_back(
                {kFlagsNew, Imf::FLOAT, reinterpret_cast<char*>(flagValues.data()), 4});
        }
        // Deep writers do not convert pixel types: HALF channels are written from half copies.
        std::vector<std::vector<Imath::half>> halfCopies;
        for (auto& t : targets) {
            const Imf::Channel* ch = list.findChannel(t.name);
            if (!ch || ch->type != Imf::HALF || t.type != Imf::FLOAT) continue;
            const float* v = reinterpret_cast<const float*>(t.base);
            halfCopies.emplace_back(image.sampleCount());
            auto& h = halfCopies.back();
            for (std::size_t i = 0; i < h.size(); ++i) h[i] = Imath::half(v[i]);
            t.type = Imf::HALF;
            t.base = reinterpret_cast<char*>(h.data());
            t.stride = sizeof(Imath::half);
        }
        std::vector<std::uint32_t> counts = image.sampleCounts();
        BandBuffer band(image, counts.data(), targets.size());
        const Box2i& dw = image.dataWindow();
        const int threads = resolveThreads(options.threads);
        if (options.tiled) {
            Imf::DeepTiledOutputFile out(path.c_str(), header, threads);
            const int tileRows = out.tileYSize();
            for (int ty = 0; ty < out.numYTiles(0); ++ty) {
                const int y0 = dw.min.y + ty * tileRows;
                const int y1 = std::min(dw.max.y, y0 + tileRows - 1);
                out.setFrameBuffer(band.make(y0, y1, targets));
                out.writeTiles(0, out.numXTiles(0) - 1, ty, ty, 0, 0);
            }
        } else {
            Imf::DeepScanLineOutputFile out(path.c_str(), header, threads);
            const bool decreasing = header.lineOrder() == Imf::DECREASING_Y;
            const int rows = image.height();
            for (int done = 0; done < rows;) {
                const int n = std::min(kBandRows, rows - done);
                const int y0 = decreasing ? dw.max.y - done - n + 1 : dw.min.y + done;
                out.setFrameBuffer(band.make(y0, y0 + n - 1, targets));
                out.writePixels(n);
                done += n;
            }
        }
    });
}

const char* fileChannelRole(const DeepImage& image, const std::string& name) {
    const int i = image.findChannel(name);
    if (i >= 0) return toString(image.channels()[std::size_t(i)].role);
    if (name == "Z") return "depth";
    if (name == "ZBack") return "depth-back";
    if (name == kMaskNew1 || name == kMaskOld1) return "mask-low";
    if (name == kMaskNew2 || name == kMaskOld2) return "mask-high";
    return "flags";
}

} // namespace deep
