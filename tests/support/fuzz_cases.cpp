#include "fuzz_cases.h"

#include <deep/error.h>
#include <deep/flatten.h>
#include <deep/holdout.h>
#include <deep/image_stats.h>
#include <deep/merge.h>

#include <cmath>
#include <cstring>
#include <limits>

namespace deeptest {

deep::ReadLimits fuzzLimits() {
    deep::ReadLimits l;
    l.maxSamplesPerPixel = 1u << 12;
    l.maxTotalSamples = 1u << 20;
    l.maxBytes = 256ull << 20;
    l.maxPixels = 1u << 22;
    return l;
}

bool isExr(const std::uint8_t* data, std::size_t size) {
    static const std::uint8_t kMagic[4] = {0x76, 0x2f, 0x31, 0x01};
    return size >= 4 && std::memcmp(data, kMagic, 4) == 0;
}

namespace {

// --- Reading ---

std::string unnamed(const deep::Error& e, const std::string& path) {
    return std::string(e.what()).find(path) == std::string::npos
               ? std::string("error does not name the file: ") + e.what()
               : std::string();
}

const void* samplesOf(const deep::DeepImage& im, int c) {
    return im.channels()[std::size_t(c)].type == deep::ChannelType::Uint
               ? static_cast<const void*>(im.uintData(c))
               : static_cast<const void*>(im.channelData(c));
}

// Same windows, channels and counts, and the same bits in every per-sample array compared.
std::string bitsDiffer(const deep::DeepImage& a, const deep::DeepImage& b, bool depth, bool masks) {
    if (a.dataWindow() != b.dataWindow() || a.channelCount() != b.channelCount() ||
        a.offsets() != b.offsets())
        return "windows, channels or counts differ";
    const std::size_t n = a.sampleCount();
    if (n == 0) return "";
    if (depth &&
        (std::memcmp(a.zFront(), b.zFront(), 4 * n) || std::memcmp(a.zBack(), b.zBack(), 4 * n)))
        return "Z or ZBack differ";
    if (masks &&
        (std::memcmp(a.masks(), b.masks(), 8 * n) || std::memcmp(a.flags(), b.flags(), 4 * n)))
        return "masks or flags differ";
    for (int c = 0; c < a.channelCount(); ++c) {
        if (a.channels()[std::size_t(c)].name != b.channels()[std::size_t(c)].name)
            return "channel names differ";
        if (std::memcmp(samplesOf(a, c), samplesOf(b, c), 4 * n))
            return "channel " + a.channels()[std::size_t(c)].name + " differs";
    }
    return "";
}

std::string roundTrip(const deep::DeepImage& image, const deep::ReadOptions& ro,
                      const std::string& scratch) {
    if (image.sampleCount() > 4096 || image.pixelCount() > 65536) return "";
    deep::WriteOptions wo;
    wo.threads = 1;
    try {
        deep::writeDeepImage(scratch, image, wo);
    } catch (const deep::Error& e) {
        return unnamed(e, scratch); // writing may refuse (a reserved channel name), saying why
    }
    deep::ReadOptions again = ro;
    again.part = 0;
    again.partName.clear();
    try {
        const std::string d =
            bitsDiffer(image, deep::readDeepImage(scratch, again), image.hasZ(), image.hasMasks());
        return d.empty() ? d : "write and read back: " + d;
    } catch (const deep::Error& e) {
        return std::string("what was written does not read back: ") + e.what();
    }
}

} // namespace

std::string checkReading(const std::string& path, const deep::ReadLimits& limits,
                         const std::string& scratch) {
    try {
        const std::vector<deep::PartInfo> parts = deep::listParts(path);
        for (const deep::PartInfo& p : parts) {
            if (p.index >= 4) break;
            deep::ReadOptions ro;
            ro.part = p.index;
            ro.limits = limits;
            ro.threads = 1;
            try {
                const deep::DeepImage image = deep::readDeepImage(path, ro);
                if (deep::computeStats(image, {1, {}}).samples != image.sampleCount())
                    return "stats disagree with the image";
                const std::string rt = roundTrip(image, ro, scratch);
                if (!rt.empty()) return rt;
            } catch (const deep::Error& e) {
                if (!unnamed(e, path).empty()) return unnamed(e, path);
            }
            if (!p.deep) continue;
            try {
                (void)deep::readSampleCounts(path, ro);
            } catch (const deep::Error& e) {
                if (!unnamed(e, path).empty()) return unnamed(e, path);
            }
        }
    } catch (const deep::Error& e) {
        return unnamed(e, path);
    }
    return "";
}

namespace {

// --- Operations ---

// Reads a fuzz input front to back; past the end everything reads as 0.
class ByteReader {
public:
    ByteReader(const std::uint8_t* data, std::size_t size) : data_(data), size_(size) {}
    std::uint8_t byte() { return at_ < size_ ? data_[at_++] : 0; }
    std::uint32_t word() {
        std::uint32_t w = 0;
        for (int i = 0; i < 4; ++i) w |= std::uint32_t(byte()) << (8 * i);
        return w;
    }
    // Mostly ordinary numbers, sometimes the awkward ones, sometimes raw bits.
    float value() {
        const std::uint8_t k = byte();
        if (k < 200) return (float(k) - 40.0f) / 80.0f; // -0.5 .. 2, step 1/80
        static const float special[] = {0.0f,
                                        -0.0f,
                                        1.0f,
                                        -1.0f,
                                        std::numeric_limits<float>::infinity(),
                                        -std::numeric_limits<float>::infinity(),
                                        std::numeric_limits<float>::quiet_NaN(),
                                        std::numeric_limits<float>::denorm_min(),
                                        std::numeric_limits<float>::min(),
                                        std::numeric_limits<float>::max(),
                                        -std::numeric_limits<float>::max(),
                                        1e-30f,
                                        1.0f - 1e-7f,
                                        1e30f,
                                        65504.0f,
                                        0.999f};
        if (k < 216) return special[k - 200];
        const std::uint32_t bits = word();
        float f;
        std::memcpy(&f, &bits, 4);
        return f;
    }
    deep::Mask mask() {
        const std::uint8_t k = byte();
        if (k < 64) return 0;
        if (k < 128) return deep::kMaskFull;
        if (k < 192) return deep::Mask(word()) | (deep::Mask(word()) << 32);
        return deep::Mask(1) << (k % 64);
    }

private:
    const std::uint8_t* data_;
    std::size_t size_;
    std::size_t at_ = 0;
};

// `ringing`: how far a filter with negative lobes (Mitchell) may take alpha outside [0, 1].
std::string checkFlat(const deep::FlatImage& flat, const char* what, float ringing = 0.0f) {
    for (int c = 0; c < flat.channelCount(); ++c) {
        const std::string& name = flat.channelNames()[std::size_t(c)];
        const bool alpha = name == "A" || name == "AR" || name == "AG" || name == "AB";
        const float* p = flat.plane(c);
        for (std::size_t i = 0; i < flat.pixelCount(); ++i) {
            if (std::isnan(p[i])) return std::string(what) + ": NaN in flattened " + name;
            if (alpha && !(p[i] >= -ringing && p[i] <= 1.0f + ringing))
                return std::string(what) + ": flattened " + name + " = " + std::to_string(p[i]) +
                       " outside [0, 1]";
        }
    }
    return "";
}

deep::DeepImage shifted(const deep::DeepImage& image, int dx, int dy) {
    deep::Box2i dw = image.dataWindow();
    dw.min += Imath::V2i(dx, dy);
    dw.max += Imath::V2i(dx, dy);
    deep::DeepImage moved(dw, image.channels());
    moved.setSampleCounts(image.sampleCounts());
    moved.setHasMasks(image.hasMasks());
    moved.setHasZBack(image.hasZBack());
    const std::size_t n = image.sampleCount();
    if (n == 0) return moved;
    std::memcpy(moved.zFront(), image.zFront(), 4 * n);
    std::memcpy(moved.zBack(), image.zBack(), 4 * n);
    std::memcpy(moved.masks(), image.masks(), 8 * n);
    std::memcpy(moved.flags(), image.flags(), 4 * n);
    for (int c = 0; c < image.channelCount(); ++c)
        std::memcpy(const_cast<void*>(samplesOf(moved, c)), samplesOf(image, c), 4 * n);
    return moved;
}

} // namespace

deep::DeepImage byteImage(const std::uint8_t* data, std::size_t size) {
    ByteReader in(data, size);
    const std::uint8_t dims = in.byte();
    const int w = 1 + (dims & 7), h = 1 + ((dims >> 3) & 7);
    const std::uint8_t set = in.byte();
    std::vector<deep::Channel> channels;
    const deep::ChannelType ft = set & 0x40 ? deep::ChannelType::Half : deep::ChannelType::Float;
    auto add = [&](const char* name, deep::ChannelType t) {
        deep::Channel c;
        c.name = name;
        c.type = t;
        channels.push_back(c);
    };
    if (set & 1) add("A", ft);
    if (set & 2) {
        add("R", ft);
        add("G", ft);
        add("B", ft);
    }
    if (set & 4) {
        add("AR", ft);
        add("AG", ft);
        add("AB", ft);
    }
    if (set & 8) add("id", deep::ChannelType::Uint);
    if (set & 16) add("spec.R", ft);
    deep::assignRoles(channels);
    const Imath::V2i origin(int(std::int8_t(in.byte())), int(std::int8_t(in.byte())));
    deep::DeepImage image(deep::Box2i(origin, origin + Imath::V2i(w - 1, h - 1)), channels);
    std::vector<std::uint32_t> counts(image.pixelCount());
    for (auto& c : counts) c = in.byte() % 6;
    image.setSampleCounts(counts);
    for (std::size_t i = 0; i < image.sampleCount(); ++i) {
        const float z = in.value() * 10.0f;
        const std::uint8_t step = in.byte();
        image.zFront()[i] = z;
        image.zBack()[i] = step < 96 ? z : step < 224 ? z + in.value() * 4.0f : in.value();
        image.masks()[i] = in.mask();
        const std::uint8_t f = in.byte();
        image.flags()[i] = deep::Flags(f & 7) | (f & 0x80 ? deep::Flags(in.byte()) << 8 : 0) |
                           (f & 0x40 ? 0x10 : 0);
        for (int c = 0; c < image.channelCount(); ++c) {
            if (image.channels()[std::size_t(c)].type == deep::ChannelType::Uint)
                image.uintData(c)[i] = in.byte();
            else
                image.channelData(c)[i] = in.value();
        }
    }
    image.setHasMasks(!(set & 0x20));
    image.setHasZBack(true);
    return image;
}

std::string checkOperations(const deep::DeepImage& image, std::uint8_t choice) {
    std::string bad;
    auto check = [&](const std::string& r) {
        if (bad.empty()) bad = r;
    };
    deep::FlattenOptions fo;
    fo.threads = 1;
    deep::FlattenStats stats;
    check(checkFlat(deep::flatten(image, fo, &stats), "analytic box"));
    if (stats.samples != image.sampleCount()) check("flatten did not see every sample");
    fo.mode = deep::FlattenMode::Numeric;
    fo.steps = 1 + choice % 7;
    check(checkFlat(deep::flatten(image, fo, &stats), "numeric"));
    fo.mode = deep::FlattenMode::Analytic;
    fo.filter = deep::PixelFilter(1 + (choice >> 3) % 3);
    fo.filterWidth = choice & 0x40 ? 0.0f : 1.0f + float(choice % 5);
    // Mitchell's negative lobes ring by up to 1/18 of a step on each side of an edge, in x and y.
    check(checkFlat(deep::flatten(image, fo, &stats), "filtered",
                    fo.filter == deep::PixelFilter::Mitchell ? 0.12f : 1e-6f));
    fo.filter = deep::PixelFilter::Box;
    fo.legacy = true;
    check(checkFlat(deep::flatten(image, fo, &stats), "legacy"));
    fo.legacy = false;

    const deep::DeepImage other = shifted(image, int(choice % 3) - 1, int((choice >> 2) % 3) - 1);
    deep::MergeOptions mo;
    mo.threads = 1;
    const deep::DeepImage ab = deep::merge({&image, &other}, mo);
    const deep::DeepImage ba = deep::merge({&other, &image}, mo);
    if (ab.sampleCount() != 2 * image.sampleCount()) check("merge lost samples");
    const std::string order = bitsDiffer(ab, ba, true, true);
    if (!order.empty()) check("merge depends on the input order: " + order);
    check(checkFlat(deep::flatten(ab, fo, &stats), "flatten of a merge"));
    mo.tidy = true;
    check(checkFlat(deep::flatten(deep::merge({&image, &other}, mo), fo, &stats),
                    "flatten of a tidy merge"));
    deep::HoldoutOptions ho;
    ho.threads = 1;
    check(checkFlat(deep::flatten(deep::holdout(image, other, ho), fo, &stats),
                    "flatten of a holdout"));
    return bad;
}

} // namespace deeptest
