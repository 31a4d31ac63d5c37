// The library's operations called from many threads at once, each on its own images (with TBB
// parallelism inside each call as well): every result must be bit-identical to the same call made
// alone on one thread. Built under ThreadSanitizer once (docs/robustness.md) to look for races.
#include "compare.h"
#include "test_data.h"

#include <deep/exr_io.h>
#include <deep/flatten.h>
#include <deep/holdout.h>
#include <deep/merge.h>
#include <deep/tidy.h>

#include <Imath/half.h>
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <cstring>
#include <random>
#include <string>
#include <thread>

using namespace deep;

namespace {

// A value a HALF channel can hold.
float f2h(float v) {
    return float(Imath::half(v));
}

// A 24x20 RGBA image with masks, flags, overlapping volumes and hard surfaces, different per seed.
DeepImage randomImage(unsigned seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    DeepImage im(Box2i({int(seed % 3), 0}, {int(seed % 3) + 23, 19}), {{"A", ChannelType::Float},
                                                                       {"B", ChannelType::Half},
                                                                       {"G", ChannelType::Float},
                                                                       {"R", ChannelType::Float}});
    std::vector<std::uint32_t> counts(im.pixelCount());
    for (auto& c : counts) c = rng() % 5;
    im.setSampleCounts(counts);
    const Mask masks[] = {0, kMaskFull, 0x00000000ffffffffull, 0x0f0f0f0f0f0f0f0full, 1};
    for (std::size_t k = 0; k < im.sampleCount(); ++k) {
        const float z = 1.0f + 10.0f * u(rng);
        im.zFront()[k] = z;
        im.zBack()[k] = rng() % 2 ? z : z + 3.0f * u(rng);
        im.masks()[k] = masks[rng() % 5];
        im.flags()[k] = Flags(rng() % 4); // hard surface and matte bits
        const float a = u(rng);
        im.channelData(0)[k] = a;
        for (int c = 1; c < 4; ++c) im.channelData(c)[k] = f2h(a * u(rng));
    }
    im.setHasMasks(true);
    im.setHasZBack(true);
    return im;
}

struct Results {
    FlatImage flat, filtered;
    DeepImage merged, tidied, held;
};

Results compute(const std::vector<DeepImage>& images, std::size_t i, int threads) {
    const DeepImage& a = images[i];
    const DeepImage& b = images[(i + 1) % images.size()];
    Results r;
    FlattenOptions fo;
    fo.threads = threads;
    r.flat = flatten(a, fo);
    fo.filter = PixelFilter::Gaussian;
    r.filtered = flatten(a, fo);
    MergeOptions mo;
    mo.threads = threads;
    r.merged = merge({&a, &b}, mo);
    r.tidied = tidy(a, {threads, {}, {}});
    HoldoutOptions ho;
    ho.threads = threads;
    r.held = holdout(a, b, ho);
    return r;
}

bool sameFlat(const FlatImage& x, const FlatImage& y) {
    if (x.channelNames() != y.channelNames() || x.pixelCount() != y.pixelCount()) return false;
    for (int c = 0; c < x.channelCount(); ++c)
        if (std::memcmp(x.plane(c), y.plane(c), x.pixelCount() * sizeof(float)) != 0) return false;
    return true;
}

std::string difference(const Results& x, const Results& y) {
    if (!sameFlat(x.flat, y.flat)) return "flatten";
    if (!sameFlat(x.filtered, y.filtered)) return "filtered flatten";
    if (!deeptest::bitDifference(x.merged, y.merged).empty()) return "merge";
    if (!deeptest::bitDifference(x.tidied, y.tidied).empty()) return "tidy";
    if (!deeptest::bitDifference(x.held, y.held).empty()) return "holdout";
    return "";
}

// DEEP_TEST_INNER_THREADS, or -1.
int innerThreadsFromEnvironment() {
    const char* v = std::getenv("DEEP_TEST_INNER_THREADS");
    return v ? std::atoi(v) : -1;
}

TEST(Concurrency, OperationsOnDifferentImagesFromManyThreadsMatchSingleThreaded) {
    constexpr std::size_t kImages = 12;
    std::vector<DeepImage> images;
    for (unsigned s = 0; s < kImages; ++s) images.push_back(randomImage(100 + s));
    std::vector<Results> reference;
    for (std::size_t i = 0; i < kImages; ++i) reference.push_back(compute(images, i, 1));

    // 8 threads, each through every image in its own order, alternating the TBB arena they use
    // (the shared default one, or one of their own with 2 threads). DEEP_TEST_INNER_THREADS=1
    // makes every call use one thread (an arena of its own with no worker): what a ThreadSanitizer
    // build sees is then only the 8 threads, without oneTBB's workers, whose synchronisation
    // happens inside the uninstrumented system libtbb and shows as false races.
    const int innerThreads = innerThreadsFromEnvironment();
    constexpr int kThreads = 8, kRounds = 2;
    std::vector<std::string> failures(kThreads);
    std::vector<std::thread> pool;
    for (int t = 0; t < kThreads; ++t)
        pool.emplace_back([&, t] {
            for (int round = 0; round < kRounds; ++round)
                for (std::size_t j = 0; j < kImages; ++j) {
                    const std::size_t i = (j * 5 + std::size_t(t)) % kImages;
                    const int n = innerThreads >= 0 ? innerThreads : (t + round) % 2 ? 2 : 0;
                    const std::string d = difference(compute(images, i, n), reference[i]);
                    if (!d.empty() && failures[std::size_t(t)].empty())
                        failures[std::size_t(t)] = d + " of image " + std::to_string(i);
                }
        });
    for (auto& th : pool) th.join();
    for (int t = 0; t < kThreads; ++t) EXPECT_EQ(failures[std::size_t(t)], "") << "thread " << t;
}

TEST(Concurrency, ReadingAndWritingDifferentFilesFromManyThreads) {
    const std::string dir = deeptest::scratchDir("concurrency_io");
    constexpr int kThreads = 6;
    const int innerThreads = innerThreadsFromEnvironment(); // see above
    std::vector<DeepImage> images;
    for (int s = 0; s < kThreads; ++s) images.push_back(randomImage(200 + unsigned(s)));
    std::vector<std::string> failures(kThreads);
    std::vector<std::thread> pool;
    for (int t = 0; t < kThreads; ++t)
        pool.emplace_back([&, t] {
            const std::string path = dir + "/image" + std::to_string(t) + ".exr";
            for (int round = 0; round < 3; ++round) {
                WriteOptions wo;
                wo.tiled = round == 1;
                wo.threads = innerThreads > 0 ? innerThreads : 0;
                writeDeepImage(path, images[std::size_t(t)], wo);
                ReadOptions ro;
                ro.threads = wo.threads;
                const DeepImage back = readDeepImage(path, ro);
                const std::string d = deeptest::bitDifference(back, images[std::size_t(t)]);
                if (!d.empty() && failures[std::size_t(t)].empty()) failures[std::size_t(t)] = d;
            }
        });
    for (auto& th : pool) th.join();
    for (int t = 0; t < kThreads; ++t) EXPECT_EQ(failures[std::size_t(t)], "") << "thread " << t;
}

} // namespace
