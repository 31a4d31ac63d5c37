// The progress and cancel hook (run_options.h) of every long operation: it reaches its total,
// and a callback returning false stops the operation with Cancelled.
#include <deep/collapse.h>
#include <deep/defocus.h>
#include <deep/error.h>
#include <deep/flag_edit.h>
#include <deep/flatten.h>
#include <deep/holdout.h>
#include <deep/merge.h>
#include <deep/tidy.h>
#include <deep/transform.h>

#include "compare.h"
#include "ops_fixtures.h"

#include <gtest/gtest.h>

#include <atomic>
#include <functional>
#include <string>

using namespace deep;
using deeptest::box;
using deeptest::channel;

namespace {

DeepImage image() {
    return deeptest::randomImage(box(0, 0, 23, 17), {channel("R"), channel("A")}, 11, 4);
}

// Runs `op` with a callback that counts calls and checks done <= total, and returns the last
// (done, total) it saw.
std::pair<std::size_t, std::size_t>
lastProgress(const std::function<void(const ProgressCallback&)>& op) {
    std::atomic<std::size_t> done{0}, total{0};
    op([&](std::size_t d, std::size_t t) {
        EXPECT_LE(d, t);
        if (d > done) done = d;
        total = t;
        return true;
    });
    return {done, total};
}

// Runs `op` with a callback that cancels at its first call; expects Cancelled naming `name`.
void expectCancelled(const std::string& name,
                     const std::function<void(const ProgressCallback&)>& op) {
    std::atomic<int> calls{0};
    try {
        op([&](std::size_t, std::size_t) {
            ++calls;
            return false;
        });
        ADD_FAILURE() << name << ": not cancelled";
    } catch (const Cancelled& e) {
        EXPECT_EQ(std::string(e.what()), name + ": cancelled");
    }
    EXPECT_GE(calls, 1) << name;
}

struct Op {
    std::string name;
    std::function<void(const ProgressCallback&)> run;
};

std::vector<Op> operations(const DeepImage& in, const DeepImage& matte) {
    return {
        {"flatten",
         [&](const ProgressCallback& p) {
             FlattenOptions o;
             o.threads = 1;
             o.progress = p;
             flatten(in, o);
         }},
        {"merge",
         [&](const ProgressCallback& p) {
             MergeOptions o;
             o.threads = 1;
             o.progress = p;
             merge({&in, &matte}, o);
         }},
        {"merge",
         [&](const ProgressCallback& p) {
             MergeOptions o;
             o.threads = 1;
             o.tidy = true;
             o.progress = p;
             merge({&in, &matte}, o);
         }},
        {"tidy",
         [&](const ProgressCallback& p) {
             TidyOptions o;
             o.threads = 1;
             o.progress = p;
             TidyStats s;
             tidy(in, o, &s);
         }},
        {"holdout",
         [&](const ProgressCallback& p) {
             HoldoutOptions o;
             o.threads = 1;
             o.progress = p;
             holdout(in, matte, o);
         }},
        {"collapse",
         [&](const ProgressCallback& p) {
             CollapseOptions o = CollapseOptions::recommended();
             o.threads = 1;
             o.progress = p;
             collapse(in, o);
         }},
        {"defocus",
         [&](const ProgressCallback& p) {
             DefocusCamera cam;
             cam.focusDistance = 2.0;
             cam.imageWidthPx = 24;
             cam.fStop = 1.4;
             DefocusOptions o;
             o.threads = 1;
             o.progress = p;
             defocus(in, cam, o);
         }},
        {"transform",
         [&](const ProgressCallback& p) {
             TransformOptions o;
             o.threads = 1;
             o.progress = p;
             transform(in, Affine2D::rotate(10, 12, 9), o);
         }},
    };
}

} // namespace

TEST(Progress, EveryLongOperationReachesItsTotal) {
    const DeepImage in = image();
    DeepImage matte = deeptest::randomImage(box(0, 0, 23, 17), {channel("R"), channel("A")}, 12, 2);
    setMatte(matte, true);
    for (const Op& op : operations(in, matte)) {
        const auto [done, total] = lastProgress(op.run);
        EXPECT_GT(total, 0u) << op.name;
        EXPECT_EQ(done, total) << op.name;
    }
}

TEST(Progress, ACallbackReturningFalseCancelsEveryLongOperation) {
    const DeepImage in = image();
    DeepImage matte = deeptest::randomImage(box(0, 0, 23, 17), {channel("R"), channel("A")}, 12, 2);
    setMatte(matte, true);
    for (const Op& op : operations(in, matte)) expectCancelled(op.name, op.run);
}

TEST(Progress, AHookThatNeverCancelsLeavesTheBitsAlone) {
    const DeepImage in = image();
    TidyOptions quiet, watched;
    watched.progress = [](std::size_t, std::size_t) { return true; };
    TidyStats s;
    EXPECT_EQ(deeptest::bitDifference(tidy(in, quiet, &s), tidy(in, watched, &s)), "");
    FlattenOptions fq, fw;
    fw.progress = watched.progress;
    const FlatImage a = flatten(in, fq), b = flatten(in, fw);
    for (int c = 0; c < a.channelCount(); ++c)
        for (std::size_t p = 0; p < a.pixelCount(); ++p) ASSERT_EQ(a.plane(c)[p], b.plane(c)[p]);
}
