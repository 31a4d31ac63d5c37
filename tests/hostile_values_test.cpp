// The numerical hostility policy of docs/robustness.md, case by case, through flatten, merge,
// merge --tidy, holdout, a file round trip and the tools: NaN and infinite values, negative alpha,
// alpha > 1, ZBack < Z, NaN and infinite depths, negative depth, denormals (also under FTZ/DAZ).
#include "compare.h"
#include "deep_builder.h"
#include "test_data.h"

#include <deep/error.h>
#include <deep/exr_io.h>
#include <deep/flatten.h>
#include <deep/holdout.h>
#include <deep/merge.h>
#include <deep/tidy.h>
#include <deep/value_check.h>

#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfDeepFrameBuffer.h>
#include <OpenEXR/ImfDeepScanLineOutputFile.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfPartType.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <sstream>

#if defined(__x86_64__) || defined(__SSE__)
#include <xmmintrin.h>
#define DEEP_HAVE_MXCSR 1
#endif

using namespace deep;
using deeptest::makeImage;
using deeptest::S;

namespace {

const float kNan = std::numeric_limits<float>::quiet_NaN();
const float kInf = std::numeric_limits<float>::infinity();
const float kDenorm = std::numeric_limits<float>::denorm_min();

// A NaN with a payload, to see that bits are carried and not canonicalised.
float payloadNan() {
    const std::uint32_t bits = 0x7fc12345u;
    float f;
    std::memcpy(&f, &bits, 4);
    return f;
}

// Behind every hostile sample but the denormal ones: an opaque red surface at depth 10, so
// what the hostile sample did shows in the flattened pixel.
const S kBack{10, 10, 1, 0, 0, 1};

enum Case {
    NanColor,
    InfColor,
    NanAlpha,
    NegativeAlpha,
    AlphaAboveOne,
    ReversedDepth,
    NanDepth,
    MinusInfFront,
    EndlessVolume,
    NegativeDepth,
    DenormalAlpha,
    DenormalColor,
    InfAlpha,
    InfinitePoint,
    kCases
};

DeepImage hostileImage() {
    std::vector<std::vector<S>> px(kCases);
    px[NanColor] = {{1, 1, payloadNan(), 0.25f, 0, 0.5f}, kBack};
    px[InfColor] = {{1, 1, 0, kInf, 0, 0.5f}, kBack};
    px[NanAlpha] = {{1, 1, 0.25f, 0, 0, kNan}, kBack};
    px[NegativeAlpha] = {{1, 1, 0.1f, 0, 0, -0.5f}, kBack};
    px[AlphaAboveOne] = {{1, 1, 0.5f, 0, 0, 2.0f}, kBack};
    px[ReversedDepth] = {{3, 2, 0.5f, 0, 0, 0.5f}, kBack};
    px[NanDepth] = {{kNan, 1, 0.5f, 0, 0, 0.5f}, kBack};
    px[MinusInfFront] = {{-kInf, 1, 0.5f, 0, 0, 0.5f}, kBack};
    px[EndlessVolume] = {{1, kInf, 0.5f, 0, 0, 0.5f}, kBack};
    px[NegativeDepth] = {{-2, -2, 0, 0.5f, 0, 0.5f}, kBack};
    px[DenormalAlpha] = {{1, 1, 0, 0, 0, kDenorm}};
    px[DenormalColor] = {{1, 1, kDenorm, 0, 0, 0}};
    px[InfAlpha] = {{1, 1, 0.25f, 0, 0, kInf}, kBack};
    px[InfinitePoint] = {{kInf, kInf, 0.5f, 0, 0, 0.5f}}; // legal: a point at infinity
    return makeImage(kCases, 1, px);
}

struct Px {
    float r, g, b, a, z;
};
Px at(const FlatImage& f, int x) {
    return {f.at(f.findChannel("R"), x, 0), f.at(f.findChannel("G"), x, 0),
            f.at(f.findChannel("B"), x, 0), f.at(f.findChannel("A"), x, 0),
            f.at(f.findChannel("Z"), x, 0)};
}

#define EXPECT_PX(p, R, G, B, A, Z)                                                                \
    do {                                                                                           \
        EXPECT_NEAR((p).r, R, 1e-6);                                                               \
        EXPECT_NEAR((p).g, G, 1e-6);                                                               \
        EXPECT_NEAR((p).b, B, 1e-6);                                                               \
        EXPECT_NEAR((p).a, A, 1e-6);                                                               \
        EXPECT_EQ((p).z, float(Z));                                                                \
    } while (0)

TEST(HostileValues, CountedByKind) {
    const ValueCounts v = countValues(hostileImage());
    EXPECT_EQ(v.samples, 25u);
    EXPECT_EQ(v.nonFinite, 4u); // NaN colour, inf colour, NaN alpha, inf alpha
    EXPECT_EQ(v.alphaNegative, 1u);
    EXPECT_EQ(v.alphaAboveOne, 1u);
    EXPECT_EQ(v.nanDepth, 1u);
    EXPECT_EQ(v.reversedDepth, 1u);
    EXPECT_EQ(v.infiniteDepth, 2u); // -inf front, endless volume
    EXPECT_EQ(v.negativeDepth, 1u);
    EXPECT_EQ(v.denormal, 2u);
    EXPECT_TRUE(v.anyRepaired());
    EXPECT_EQ(v.describe(),
              "4 NaN/infinite value(s), 1 alpha(s) < 0, 1 alpha(s) > 1, 1 NaN depth(s), "
              "1 ZBack < Z, 2 infinite depth(s)");
    EXPECT_FALSE(countValues(makeImage(1, 1, {{kBack, {-1, -1, 0, 0, 0, kDenorm}}})).anyRepaired());
}

TEST(HostileValues, FlattenSanitisesEachCaseAsDocumented) {
    FlattenStats stats;
    const FlatImage f = flatten(hostileImage(), {}, &stats);
    EXPECT_EQ(stats.samples, 25u);
    EXPECT_EQ(stats.nonFiniteValues, 4u);
    EXPECT_EQ(stats.alphaClamped, 2u);
    EXPECT_EQ(stats.badDepths, 4u); // reversed (swapped), NaN and -inf (dropped), endless (a point)
    EXPECT_PX(at(f, NanColor), 0.5, 0.25, 0, 1, 1);  // NaN read as 0
    EXPECT_PX(at(f, InfColor), 0.5, 0, 0, 1, 1);     // inf read as 0
    EXPECT_PX(at(f, NanAlpha), 1.25, 0, 0, 1, 10);   // alpha 0: pure emission, adds no alpha
    EXPECT_PX(at(f, InfAlpha), 1.25, 0, 0, 1, 10);
    EXPECT_PX(at(f, NegativeAlpha), 1.1, 0, 0, 1, 10);   // clamped to 0
    EXPECT_PX(at(f, AlphaAboveOne), 0.5, 0, 0, 1, 1);    // clamped to 1: hides the background
    EXPECT_PX(at(f, ReversedDepth), 1.0, 0, 0, 1, 2);    // the volume [2, 3]
    EXPECT_PX(at(f, NanDepth), 1, 0, 0, 1, 10);          // dropped
    EXPECT_PX(at(f, MinusInfFront), 1, 0, 0, 1, 10);     // dropped
    EXPECT_PX(at(f, EndlessVolume), 1.0, 0, 0, 1, 1);    // a point at its front
    EXPECT_PX(at(f, NegativeDepth), 0.5, 0.5, 0, 1, -2); // legal: in front, at -2
    // Denormals are values like any other: kept exactly, never flushed.
    EXPECT_EQ(at(f, DenormalAlpha).a, kDenorm);
    EXPECT_EQ(at(f, DenormalAlpha).z, 1.0f);
    EXPECT_EQ(at(f, DenormalColor).r, kDenorm);
    EXPECT_EQ(at(f, DenormalColor).a, 0.0f);
    EXPECT_TRUE(std::isinf(at(f, DenormalColor).z));  // adds no alpha: no depth
    EXPECT_EQ(at(f, InfinitePoint).r, 0.5f);          // composited like any point, at infinity
    EXPECT_EQ(at(f, InfinitePoint).a, 0.5f);
    EXPECT_TRUE(std::isinf(at(f, InfinitePoint).z));

    // The reversed sample flattens exactly as its swapped form.
    const FlatImage swapped = flatten(makeImage(1, 1, {{{2, 3, 0.5f, 0, 0, 0.5f}, kBack}}));
    for (int c = 0; c < f.channelCount(); ++c)
        EXPECT_EQ(f.at(c, ReversedDepth, 0), swapped.at(c, 0, 0)) << f.channelNames()[c];
    // Numeric mode and the legacy path follow the same policy.
    FlattenOptions o;
    o.mode = FlattenMode::Numeric;
    FlattenStats ns;
    const FlatImage n = flatten(hostileImage(), o, &ns);
    EXPECT_EQ(ns.nonFiniteValues, 4u);
    EXPECT_EQ(ns.alphaClamped, 2u);
    EXPECT_EQ(ns.badDepths, 4u);
    for (int x = 0; x < kCases; ++x) {
        EXPECT_NEAR(at(n, x).r, at(f, x).r, 1e-6) << x;
        EXPECT_NEAR(at(n, x).a, at(f, x).a, 1e-6) << x;
    }
}

// Every sample of a pixel as its bits (channels by name), sorted: what a lossless operation keeps.
using SampleBits = std::array<std::uint32_t, 7>;
std::vector<SampleBits> pixelBits(const DeepImage& im, std::size_t p) {
    std::vector<SampleBits> out;
    const SampleRange r = im.samples(p);
    auto bits = [](float f) {
        std::uint32_t b;
        std::memcpy(&b, &f, 4);
        return b;
    };
    for (std::size_t k = r.begin; k < r.end(); ++k) {
        SampleBits s{bits(im.zFront()[k]), bits(im.zBack()[k]), im.flags()[k], 0, 0, 0, 0};
        int i = 3;
        for (const char* name : {"R", "G", "B", "A"})
            s[std::size_t(i++)] = bits(im.channelData(im.findChannel(name))[k]);
        out.push_back(s);
    }
    std::sort(out.begin(), out.end());
    return out;
}

TEST(HostileValues, MergeKeepsEveryBit) {
    const DeepImage img = hostileImage();
    const DeepImage clean =
        makeImage(kCases, 1, std::vector<std::vector<S>>(kCases, {{5, 5, 0, 0, 1, 0.5f}}));
    const DeepImage one = merge({&img});
    const DeepImage two = merge({&clean, &img});
    ASSERT_EQ(one.sampleCount(), img.sampleCount());
    ASSERT_EQ(two.sampleCount(), img.sampleCount() + clean.sampleCount());
    for (std::size_t p = 0; p < img.pixelCount(); ++p) {
        EXPECT_EQ(pixelBits(one, p), pixelBits(img, p)) << p;
        std::vector<SampleBits> both = pixelBits(img, p);
        const std::vector<SampleBits> c = pixelBits(clean, p);
        both.insert(both.end(), c.begin(), c.end());
        std::sort(both.begin(), both.end());
        EXPECT_EQ(pixelBits(two, p), both) << p;
    }
    // The NaN payload itself survives.
    const SampleRange r = one.samples(std::size_t(NanColor));
    bool payload = false;
    for (std::size_t k = r.begin; k < r.end(); ++k) {
        std::uint32_t b;
        std::memcpy(&b, &one.channelData(one.findChannel("R"))[k], 4);
        payload = payload || b == 0x7fc12345u;
    }
    EXPECT_TRUE(payload);
}

// Equal to 1e-6, or the same infinity (Z where nothing adds alpha).
void expectClose(float a, float b, const std::string& channel, int x) {
    if (std::isinf(a) && a == b) return;
    EXPECT_NEAR(a, b, 1e-6) << channel << " case " << x;
}

TEST(HostileValues, TidyRepairsAsFlattenReadsThemAndCounts) {
    const DeepImage img = hostileImage();
    TidyStats ts;
    const DeepImage t = tidy(img, {0, {}, {}}, &ts);
    EXPECT_EQ(ts.droppedSamples, 2u); // NaN depth, -inf front
    EXPECT_EQ(ts.swappedDepths, 1u);
    EXPECT_EQ(ts.endlessVolumes, 1u);
    EXPECT_EQ(ts.nonFiniteValues, 4u);
    EXPECT_EQ(ts.alphaClamped, 2u);
    EXPECT_TRUE(ts.repaired());
    EXPECT_FALSE(countValues(t).anyRepaired()) << countValues(t).describe();
    // The picture does not change, and flattening the tidy image repairs nothing more.
    FlattenStats fs;
    const FlatImage a = flatten(img), b = flatten(t, {}, &fs);
    EXPECT_EQ(fs.nonFiniteValues + fs.alphaClamped + fs.badDepths, 0u);
    for (int c = 0; c < a.channelCount(); ++c)
        for (int x = 0; x < kCases; ++x)
            expectClose(a.at(c, x, 0), b.at(c, x, 0), a.channelNames()[c], x);
    // merge --tidy is the same operation.
    MergeOptions mo;
    mo.tidy = true;
    EXPECT_EQ(deeptest::bitDifference(merge({&img}, mo), t), "");
}

TEST(HostileValues, HoldoutRepairsWhereItRebuilds) {
    const DeepImage img = hostileImage();
    // A holdout of alpha 0.5 at depth 100 in every pixel: behind everything but the point at
    // infinity (which it halves), so it cuts nothing else, but every pixel is rebuilt.
    const DeepImage far =
        makeImage(kCases, 1, std::vector<std::vector<S>>(kCases, {{100, 100, 0, 0, 0, 0.5f}}));
    const DeepImage held = holdout(img, far);
    EXPECT_FALSE(countValues(held).anyRepaired()) << countValues(held).describe();
    const FlatImage a = flatten(img), b = flatten(held);
    for (int c = 0; c < a.channelCount(); ++c)
        for (int x = 0; x < kCases; ++x)
            if (x != InfinitePoint)
                expectClose(a.at(c, x, 0), b.at(c, x, 0), a.channelNames()[c], x);
    EXPECT_NEAR(at(b, InfinitePoint).r, 0.25, 1e-6);
    EXPECT_NEAR(at(b, InfinitePoint).a, 0.25, 1e-6);
}

TEST(HostileValues, FilesKeepEveryBit) {
    const std::string path = deeptest::scratchDir("hostile_values") + "/hostile.exr";
    const DeepImage img = hostileImage();
    writeDeepImage(path, img);
    EXPECT_EQ(deeptest::bitDifference(readDeepImage(path), img), "");
}

// Flags stored as floats that are not integers in [0, 65535]: NaN, negative and too large read as
// 0 (legacy volumetric) and are counted in one warning; a fraction is read with floor (OpenDCX).
TEST(HostileValues, DamagedFlagValuesReadAsLegacyAndAreCounted) {
    const std::string path = deeptest::scratchDir("hostile_flags") + "/flags.exr";
    const float flags[] = {1.0f, 2.5f, kNan, -1.0f, 70000.0f};
    const int w = 5;
    {
        const Box2i dw(Imath::V2i(0, 0), Imath::V2i(w - 1, 0));
        Imf::Header header(dw, dw);
        header.setType(Imf::DEEPSCANLINE);
        header.compression() = Imf::ZIPS_COMPRESSION;
        for (const char* c : {"Z", "A", "deepabuf.sp1", "deepabuf.sp2", "deepmeta.flags"})
            header.channels().insert(c, Imf::Channel(Imf::FLOAT));
        std::vector<unsigned> counts(w, 1);
        std::vector<float> z(w, 1.0f), a(w, 0.5f), zero(w, 0.0f), f(flags, flags + w);
        std::vector<std::vector<char*>> ptrs(5);
        std::vector<float>* data[] = {&z, &a, &zero, &zero, &f};
        Imf::DeepFrameBuffer fb;
        fb.insertSampleCountSlice(Imf::Slice(Imf::UINT, reinterpret_cast<char*>(counts.data()),
                                             sizeof(unsigned), sizeof(unsigned) * w));
        const char* names[] = {"Z", "A", "deepabuf.sp1", "deepabuf.sp2", "deepmeta.flags"};
        for (int c = 0; c < 5; ++c) {
            for (float& v : *data[c]) ptrs[std::size_t(c)].push_back(reinterpret_cast<char*>(&v));
            fb.insert(names[c], Imf::DeepSlice(Imf::FLOAT,
                                               reinterpret_cast<char*>(ptrs[std::size_t(c)].data()),
                                               sizeof(char*), sizeof(char*) * w, sizeof(float)));
        }
        Imf::DeepScanLineOutputFile out(path.c_str(), header);
        out.setFrameBuffer(fb);
        out.writePixels(1);
    }
    std::vector<std::string> warnings;
    setLogHandler([&](const std::string& m) { warnings.push_back(m); });
    const DeepImage img = readDeepImage(path);
    setLogHandler([](const std::string& m) {
        std::fprintf(stderr, "warning: %s\n", m.c_str());
    }); // as before
    ASSERT_EQ(img.sampleCount(), std::size_t(w));
    const Flags expected[] = {kFlagHardSurface, kFlagMatte, 0, 0, 0};
    for (int k = 0; k < w; ++k) EXPECT_EQ(img.flags()[k], expected[k]) << k;
    ASSERT_EQ(warnings.size(), 1u);
    EXPECT_NE(warnings[0].find(path), std::string::npos) << warnings[0];
    EXPECT_NE(
        warnings[0].find("3 sample(s) had a flags value that is not an integer in [0, 65535]"),
        std::string::npos)
        << warnings[0];
}

#ifdef DEEP_HAVE_MXCSR
// Flush-to-zero and denormals-are-zero (what Embree recommends in render threads) on the calling
// thread: masks are integers and never pass through float arithmetic, so nothing changes.
TEST(HostileValues, MasksSurviveFlushToZeroAndDenormalsAreZero) {
    const Mask patterns[] = {1,                      // bits 0..31 are a denormal float
                             Mask(1) << 32,          // bits 32..63 are a denormal float
                             0x80000000u,            // -0.0
                             0x7f800001u,            // a signalling NaN
                             kMaskFull,              // two NaNs
                             0x00000000007fffffull}; // the largest denormal
    std::vector<std::vector<S>> px;
    for (Mask m : patterns) px.push_back({{1, 1, 0.5f, 0.25f, 0, 0.5f, m, kFlagHardSurface}});
    const DeepImage img = makeImage(int(px.size()), 1, px);
    const FlatImage before = flatten(img);
    const std::string path = deeptest::scratchDir("hostile_ftz") + "/masks.exr";

    const unsigned saved = _mm_getcsr();
    _mm_setcsr(saved | 0x8040u); // FTZ | DAZ
    WriteOptions wo;
    wo.threads = 1;
    ReadOptions ro;
    ro.threads = 1;
    MergeOptions mo;
    mo.threads = 1;
    FlattenOptions fo;
    fo.threads = 1;
    writeDeepImage(path, merge({&img}, mo), wo);
    const DeepImage back = readDeepImage(path, ro);
    const DeepImage tidied = tidy(img, {1, {}, {}});
    const FlatImage during = flatten(img, fo);
    _mm_setcsr(saved);

    ASSERT_EQ(back.sampleCount(), img.sampleCount());
    for (std::size_t k = 0; k < img.sampleCount(); ++k) {
        EXPECT_EQ(back.masks()[k], img.masks()[k]) << k;
        EXPECT_EQ(tidied.masks()[k], img.masks()[k]) << k;
        EXPECT_EQ(back.flags()[k], img.flags()[k]) << k;
    }
    for (int c = 0; c < before.channelCount(); ++c)
        for (int x = 0; x < before.width(); ++x)
            EXPECT_EQ(during.at(c, x, 0), before.at(c, x, 0))
                << before.channelNames()[c] << " " << x;
}
#endif

// --- The tools say what they repaired or carried, naming the file ---

std::string bin(const std::string& tool) {
    return std::string(DEEP_BIN_DIR) + "/" + tool;
}

// Runs a shell command; returns its exit status and stderr.
int run(const std::string& command, std::string& err, const std::string& dir) {
    const std::string errFile = dir + "/stderr.txt";
    const int rc = std::system((command + " > /dev/null 2> " + errFile).c_str());
    std::ifstream in(errFile);
    err.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

TEST(HostileValues, ToolsPrintTheWarningCount) {
    for (const char* t :
         {"exrdeepflatten", "exrdeepmerge", "exrdeepedit", "exrdeepholdout", "exrdeepcollapse"})
        if (!std::filesystem::exists(bin(t))) GTEST_SKIP() << "tools not built";
    const std::string dir = deeptest::scratchDir("hostile_tools");
    const std::string in = dir + "/hostile.exr";
    writeDeepImage(in, hostileImage());
    const std::string counts = countValues(hostileImage()).describe();
    struct Call {
        std::string command, expect;
    };
    const std::vector<Call> calls = {
        {bin("exrdeepflatten") + " " + in + " -o " + dir + "/flat.exr",
         "exrdeepflatten: warning: " + in +
             ": sanitised 4 non-finite value(s) (as 0), 2 alpha(s) "
             "outside [0,1] (clamped), 4 bad depth(s)\n"},
        {bin("exrdeepmerge") + " " + in + " -o " + dir + "/merged.exr",
         "exrdeepmerge: warning: " + in + ": " + counts +
             "; kept bit for bit (docs/robustness.md)\n"},
        {bin("exrdeepmerge") + " " + in + " --tidy -o " + dir + "/tidy.exr",
         "exrdeepmerge: warning: " + in + ": " + counts +
             "; repaired by --tidy as flatten reads them (docs/robustness.md)\n"},
        {bin("exrdeepedit") + " " + in + " --set-matte -o " + dir + "/edit.exr",
         "exrdeepedit: warning: " + in + ": " + counts +
             "; carried through as they are (docs/robustness.md)\n"},
        {bin("exrdeepcollapse") + " " + in + " -o " + dir + "/collapsed.exr",
         "exrdeepcollapse: warning: " + in + ": " + counts +
             "; those samples are copied unclustered (docs/robustness.md)\n"},
    };
    for (const Call& c : calls) {
        std::string err;
        EXPECT_EQ(run(c.command, err, dir), 0) << c.command << "\n" << err;
        EXPECT_EQ(err, c.expect) << c.command;
    }
    std::string err;
    EXPECT_EQ(
        run(bin("exrdeepholdout") + " " + in + " " + in + " -o " + dir + "/held.exr", err, dir), 0)
        << err;
    const std::string line = "exrdeepholdout: warning: " + in + ": " + counts +
                             "; repaired as flatten reads them where the holdout has samples, kept "
                             "elsewhere (docs/robustness.md)\n";
    EXPECT_EQ(err, line + line); // once for the source, once for the holdout (the same file)
    // A clean file: not a word.
    const std::string clean = dir + "/clean.exr";
    writeDeepImage(clean, makeImage(2, 1, {{kBack}, {kBack}}));
    EXPECT_EQ(run(bin("exrdeepmerge") + " " + clean + " -o " + dir + "/clean_merged.exr", err, dir),
              0);
    EXPECT_EQ(err, "");
}

} // namespace
