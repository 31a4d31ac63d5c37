// One HoldoutRun over calls of other sizes and channels gives holdout()'s bits every call: the
// buffers it keeps (per-thread blocks, the result's arrays) carry no values from call to call.
#include "holdout_run.h"

#include <deep/holdout.h>

#include "compare.h"
#include "ops_fixtures.h"

#include <gtest/gtest.h>

using namespace deep;
using deeptest::box;
using deeptest::channel;

TEST(HoldoutRun, KeptBuffersGiveTheBitsOfAFreshHoldoutEveryCall) {
    const std::vector<Channel> rgba = {channel("R"), channel("G"), channel("B"), channel("A")};
    const std::vector<Channel> withId = {channel("R"), channel("A"),
                                         channel("id", ChannelType::Uint)};
    // Wider than one block of pixels, then smaller, then other channels, then the first again.
    const DeepImage wide = deeptest::randomImage(box(0, 0, 299, 3), rgba, 1, 6);
    const DeepImage wideMask = deeptest::randomImage(box(0, 0, 299, 3), rgba, 2, 6);
    const DeepImage small = deeptest::randomImage(box(5, 2, 14, 4), rgba, 3, 4);
    const DeepImage smallMask = deeptest::randomImage(box(0, 0, 20, 8), rgba, 4, 4);
    const DeepImage ids = deeptest::randomImage(box(0, 0, 40, 9), withId, 5, 5);
    const DeepImage idsMask = deeptest::randomImage(box(0, 0, 40, 9), withId, 6, 5);
    ASSERT_GT(wide.pixelCount(), 1000u);
    detail::HoldoutRun run;
    DeepImage result;
    struct Call {
        const DeepImage *src, *mask;
        int threads;
    };
    for (const Call& c : {Call{&wide, &wideMask, 2}, Call{&small, &smallMask, 1},
                          Call{&ids, &idsMask, 2}, Call{&wide, &wideMask, 1}}) {
        HoldoutOptions o;
        o.threads = c.threads;
        run(*c.src, *c.mask, o, result);
        const DeepImage fresh = holdout(*c.src, *c.mask, o);
        ASSERT_GT(fresh.sampleCount(), 0u);
        EXPECT_EQ(deeptest::bitDifference(result, fresh), "")
            << c.src->pixelCount() << " pixels, " << c.threads << " threads";
    }
}
