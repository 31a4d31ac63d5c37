// bench_stream: the inputs and the OpenEXR peer of bench/run_stream.sh (whole tools against
// their peers on production-size frames).
//   bench_stream --make FILE W H SPP SEED   writes a deep frame block by block (DeepRowWriter, so
//       making a 2 GB frame needs no more memory than reading it): per pixel Poisson(SPP) samples,
//       half of them hard surfaces (points; one in ten covers half the pixel, as at an edge),
//       half volumes whose depth ranges overlap each other; R, G, B, A as HALF, ZIPS, sorted.
//   bench_stream --openexr IN OUT THREADS   OpenEXR's own flatten, as a tool would use it:
//       Imf::RgbaInputFile (which composites deep scanlines through CompositeDeepScanLine) read
//       whole, written as a flat HALF RGBA EXR (ZIP).
//   bench_stream --rewrite IN OUT   IN's deep scanline part re-encoded by OpenEXR's own
//       DeepScanLineOutputFile (same header, samples and compression, OpenEXR's default zip
//       level): the bytes libdeep's writer gave before it wrote ZIPS chunks with libdeflate.
//   bench_stream --same A B   exit 0 when two deep files decode to the same samples, bit for bit
//       (windows, channels, counts, depths, masks, flags, values), read 16 rows at a time; else
//       the first difference on stderr and exit 1. File bytes may differ (another compressor).
#include <deep/deep_stream.h>

#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfDeepFrameBuffer.h>
#include <OpenEXR/ImfDeepScanLineInputFile.h>
#include <OpenEXR/ImfDeepScanLineOutputFile.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfRgbaFile.h>
#include <OpenEXR/ImfThreading.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>
#include <string>
#include <vector>

namespace {

std::uint64_t splitmix(std::uint64_t x) {
    x += 0x9E3779B97F4A7C15ull;
    x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
    x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
    return x ^ (x >> 31);
}

int make(const std::string& path, int width, int height, double spp, std::uint64_t seed) {
    const deep::Box2i window(Imath::V2i(0, 0), Imath::V2i(width - 1, height - 1));
    std::vector<deep::Channel> channels;
    for (const char* n : {"A", "B", "G", "R"}) channels.push_back({n, deep::ChannelType::Half});
    deep::DeepRowWriter writer(path, window, window);
    const int rowsPerBlock = 16;
    struct Sample {
        float zf, zb, a, r, g, b;
        deep::Mask mask;
        deep::Flags flags;
    };
    std::vector<Sample> pixel;
    std::vector<std::uint32_t> counts;
    std::vector<Sample> samples;
    for (int y0 = 0; y0 < height; y0 += rowsPerBlock) {
        const int y1 = std::min(height - 1, y0 + rowsPerBlock - 1);
        counts.clear();
        samples.clear();
        for (int y = y0; y <= y1; ++y)
            for (int x = 0; x < width; ++x) {
                std::mt19937_64 rng(splitmix(seed ^ (std::uint64_t(y) << 32 | std::uint32_t(x))));
                std::uniform_real_distribution<float> u(0.0f, 1.0f);
                const int n = std::poisson_distribution<int>(spp)(rng);
                pixel.clear();
                for (int i = 0; i < n; ++i) {
                    Sample s{};
                    const bool volume = (i & 1) != 0;
                    s.zf = 1.0f + 9.0f * u(rng);
                    s.zb = volume ? s.zf + 0.5f + 2.5f * u(rng) : s.zf;
                    s.a = volume ? 0.05f + 0.3f * u(rng) : 0.3f + 0.7f * u(rng);
                    s.r = s.a * u(rng);
                    s.g = s.a * u(rng);
                    s.b = s.a * u(rng);
                    // As a render's edges: one hard surface in ten covers half the pixel (one
                    // of four half-planes), the rest and every volume all of it.
                    static const deep::Mask halves[4] = {
                        0x00000000FFFFFFFFull, 0xFFFFFFFF00000000ull, 0x0F0F0F0F0F0F0F0Full,
                        0xF0F0F0F0F0F0F0F0ull};
                    s.mask = !volume && u(rng) < 0.1f ? halves[rng() & 3] : deep::kMaskFull;
                    s.flags = volume ? deep::kFlagsNone : deep::kFlagHardSurface;
                    pixel.push_back(s);
                }
                std::sort(pixel.begin(), pixel.end(), [](const Sample& a, const Sample& b) {
                    return a.zf < b.zf || (a.zf == b.zf && a.zb < b.zb);
                });
                counts.push_back(std::uint32_t(pixel.size()));
                samples.insert(samples.end(), pixel.begin(), pixel.end());
            }
        deep::DeepImage block(deep::Box2i(Imath::V2i(0, y0), Imath::V2i(width - 1, y1)), window,
                              channels);
        block.setSampleCounts(counts);
        block.setHasZ(true);
        block.setHasZBack(true);
        block.setHasMasks(true);
        const int a = block.findChannel("A"), r = block.findChannel("R"),
                  g = block.findChannel("G"), b = block.findChannel("B");
        for (std::size_t k = 0; k < samples.size(); ++k) {
            const Sample& s = samples[k];
            block.zFront()[k] = s.zf;
            block.zBack()[k] = s.zb;
            block.masks()[k] = s.mask;
            block.flags()[k] = s.flags;
            block.channelData(a)[k] = s.a;
            block.channelData(r)[k] = s.r;
            block.channelData(g)[k] = s.g;
            block.channelData(b)[k] = s.b;
        }
        writer.writeRows(block);
    }
    writer.finish();
    return 0;
}

int openexrFlatten(const std::string& in, const std::string& out, int threads) {
    Imf::setGlobalThreadCount(threads);
    Imf::RgbaInputFile file(in.c_str(), threads);
    const Imath::Box2i dw = file.dataWindow();
    const std::ptrdiff_t width = dw.max.x - dw.min.x + 1;
    std::vector<Imf::Rgba> pixels(std::size_t(width) * std::size_t(dw.max.y - dw.min.y + 1));
    file.setFrameBuffer(pixels.data() - dw.min.x - std::ptrdiff_t(dw.min.y) * width, 1,
                        std::size_t(width));
    file.readPixels(dw.min.y, dw.max.y);
    Imf::RgbaOutputFile o(out.c_str(), Imf::Header(file.displayWindow(), dw), Imf::WRITE_RGBA,
                          threads);
    o.setFrameBuffer(pixels.data() - dw.min.x - std::ptrdiff_t(dw.min.y) * width, 1,
                     std::size_t(width));
    o.writePixels(int(dw.max.y - dw.min.y + 1));
    return 0;
}

template <class T>
bool sameBits(const T* a, const T* b, std::size_t n) {
    return n == 0 || std::memcmp(a, b, n * sizeof(T)) == 0;
}

int rewrite(const std::string& in, const std::string& out) {
    Imf::DeepScanLineInputFile file(in.c_str());
    const Imf::Header& header = file.header();
    const Imath::Box2i dw = header.dataWindow();
    const std::ptrdiff_t w = dw.max.x - dw.min.x + 1, h = dw.max.y - dw.min.y + 1;
    const std::ptrdiff_t shift = -(dw.min.x + dw.min.y * w);
    std::vector<unsigned> counts(std::size_t(w * h));
    Imf::DeepFrameBuffer fb;
    fb.insertSampleCountSlice(Imf::Slice(Imf::UINT, reinterpret_cast<char*>(counts.data() + shift),
                                         sizeof(unsigned), sizeof(unsigned) * std::size_t(w)));
    std::vector<std::vector<char*>> pointers;
    std::vector<std::size_t> sizes;
    for (auto it = header.channels().begin(); it != header.channels().end(); ++it) {
        sizes.push_back(it.channel().type == Imf::HALF ? 2 : 4);
        pointers.emplace_back(counts.size());
        fb.insert(it.name(),
                  Imf::DeepSlice(it.channel().type,
                                 reinterpret_cast<char*>(pointers.back().data() + shift),
                                 sizeof(char*), sizeof(char*) * std::size_t(w), sizes.back()));
    }
    file.setFrameBuffer(fb);
    file.readPixelSampleCounts(dw.min.y, dw.max.y);
    std::size_t total = 0;
    for (unsigned c : counts) total += c;
    std::vector<std::vector<char>> values;
    for (std::size_t c = 0; c < pointers.size(); ++c) {
        values.emplace_back(total * sizes[c]);
        std::size_t at = 0;
        for (std::size_t p = 0; p < counts.size(); ++p) {
            pointers[c][p] = values.back().data() + at * sizes[c];
            at += counts[p];
        }
    }
    file.readPixels(dw.min.y, dw.max.y);
    Imf::DeepScanLineOutputFile o(out.c_str(), header, 1);
    o.setFrameBuffer(fb);
    o.writePixels(int(h));
    return 0;
}

int same(const std::string& pa, const std::string& pb) {
    deep::DeepRowReader a(pa), b(pb);
    auto differ = [&](const std::string& what) {
        std::fprintf(stderr, "bench_stream --same: %s and %s differ: %s\n", pa.c_str(), pb.c_str(),
                     what.c_str());
        return 1;
    };
    if (a.dataWindow() != b.dataWindow()) return differ("data window");
    deep::DeepImage ba, bb;
    const deep::Box2i dw = a.dataWindow();
    for (int y0 = dw.min.y; y0 <= dw.max.y; y0 += 16) {
        const int y1 = std::min(dw.max.y, y0 + 15);
        a.readRows(y0, y1, ba);
        b.readRows(y0, y1, bb);
        const std::string rows = "rows " + std::to_string(y0) + "-" + std::to_string(y1) + ": ";
        if (ba.channelCount() != bb.channelCount()) return differ("channels");
        for (int c = 0; c < ba.channelCount(); ++c)
            if (ba.channels()[std::size_t(c)].name != bb.channels()[std::size_t(c)].name ||
                ba.channels()[std::size_t(c)].type != bb.channels()[std::size_t(c)].type)
                return differ("channel " + ba.channels()[std::size_t(c)].name);
        if (ba.hasZ() != bb.hasZ() || ba.hasZBack() != bb.hasZBack() ||
            ba.hasMasks() != bb.hasMasks() || ba.depthType() != bb.depthType())
            return differ("depth or mask channels");
        const std::size_t n = ba.sampleCount();
        if (!sameBits(ba.offsets().data(), bb.offsets().data(), ba.offsets().size()) ||
            ba.offsets().size() != bb.offsets().size())
            return differ(rows + "sample counts");
        if (!sameBits(ba.zFront(), bb.zFront(), n) || !sameBits(ba.zBack(), bb.zBack(), n))
            return differ(rows + "depths");
        if (!sameBits(ba.masks(), bb.masks(), n) || !sameBits(ba.flags(), bb.flags(), n))
            return differ(rows + "masks or flags");
        for (int c = 0; c < ba.channelCount(); ++c) {
            const bool id = ba.channels()[std::size_t(c)].type == deep::ChannelType::Uint;
            if (id ? !sameBits(ba.uintData(c), bb.uintData(c), n)
                   : !sameBits(ba.channelData(c), bb.channelData(c), n))
                return differ(rows + "channel " + ba.channels()[std::size_t(c)].name);
        }
    }
    std::printf("same samples: %s %s\n", pa.c_str(), pb.c_str());
    return 0;
}

} // namespace

int main(int argc, char** argv) {
    try {
        const std::string mode = argc > 1 ? argv[1] : "";
        if (mode == "--make" && argc == 7)
            return make(argv[2], std::atoi(argv[3]), std::atoi(argv[4]), std::atof(argv[5]),
                        std::strtoull(argv[6], nullptr, 10));
        if (mode == "--openexr" && argc == 5)
            return openexrFlatten(argv[2], argv[3], std::atoi(argv[4]));
        if (mode == "--same" && argc == 4) return same(argv[2], argv[3]);
        if (mode == "--rewrite" && argc == 4) return rewrite(argv[2], argv[3]);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "bench_stream: %s\n", e.what());
        return 1;
    }
    std::fprintf(stderr, "usage: bench_stream --make FILE W H SPP SEED | --openexr IN OUT THREADS "
                         "| --same A B | --rewrite IN OUT\n");
    return 2;
}
