// flatten() against OpenDCX 2.02.02's own flatten of the files it wrote, on every pixel where
// OpenDCX is not affected by a bug listed in deep-semantics.md section 5 (see docs/flatten.md).
#include "test_data.h"

#include <deep/exr_io.h>
#include <deep/flatten.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <map>

using namespace deep;

namespace {

struct Sample {
    double zf, zb;
    int flags;
};

// Why OpenDCX's answer for a pixel is not the reference.
enum class Category {
    Clean,          // no matte, no overlap: OpenDCX composites exactly; must match
    LogOverlap,     // overlaps among volumetric samples only: exact split/merge; must match
    HardOverlap,    // overlaps involving a hard surface: OpenDCX uses 4 fixed slices
    MatteNoOverlap, // matte colour leaks (alpha is still right)
    MatteOverlap,   // leaks and/or slices
};

Category categorise(const std::vector<Sample>& s) {
    bool matte = false, overlap = false, hardOverlap = false;
    for (const auto& a : s) matte = matte || (a.flags & 2);
    for (std::size_t i = 0; i < s.size(); ++i)
        for (std::size_t j = i + 1; j < s.size(); ++j) {
            const auto& a = s[i];
            const auto& b = s[j];
            const bool coincident = a.zf == b.zf && a.zb == b.zb;
            const bool ov = coincident || (a.zf < b.zb && b.zf < a.zb);
            if (!ov) continue;
            overlap = true;
            if ((a.flags & 1) || (b.flags & 1)) hardOverlap = true;
        }
    if (matte) return overlap ? Category::MatteOverlap : Category::MatteNoOverlap;
    if (!overlap) return Category::Clean;
    return hardOverlap ? Category::HardOverlap : Category::LogOverlap;
}

double jsonNumber(const nlohmann::json& v) {
    return v.is_string() ? INFINITY : v.get<double>();
}

class OpenDcxFlatten : public ::testing::TestWithParam<std::string> {};

TEST_P(OpenDcxFlatten, AgreesWhereOpenDcxIsRight) {
    const std::string base = deeptest::sharedData("opendcx/" + GetParam());
    nlohmann::json samples, flat;
    std::ifstream(base + ".samples.json") >> samples;
    std::ifstream(base + ".opendcx_flatten.json") >> flat;
    const DeepImage image = readDeepImage(base + ".exr");
    const FlatImage ours = flatten(image);
    const int R = ours.findChannel("R"), G = ours.findChannel("G"), B = ours.findChannel("B"),
              A = ours.findChannel("A");

    std::map<std::pair<int, int>, std::vector<Sample>> byPixel;
    for (const auto& px : samples["pixels"])
        for (const auto& s : px["samples"])
            byPixel[{px["x"].get<int>(), px["y"].get<int>()}].push_back(
                {s["Zf"].get<double>(), s["Zb"].get<double>(), s["flags"].get<int>()});

    std::map<Category, int> count, differ;
    std::map<Category, double> maxDiff;
    for (const auto& px : flat["pixels"]) {
        const int x = px["x"], y = px["y"];
        const Category cat = categorise(byPixel[{x, y}]);
        const double dr = std::fabs(ours.at(R, x, y) - jsonNumber(px["R"]));
        const double dg = std::fabs(ours.at(G, x, y) - jsonNumber(px["G"]));
        const double db = std::fabs(ours.at(B, x, y) - jsonNumber(px["B"]));
        const double da = std::fabs(ours.at(A, x, y) - jsonNumber(px["A"]));
        const double d = std::max({dr, dg, db, da});
        ++count[cat];
        maxDiff[cat] = std::max(maxDiff[cat], d);
        if (d > 1e-5) ++differ[cat];
        switch (cat) {
        case Category::Clean:
        case Category::LogOverlap:
            EXPECT_LT(d, 1e-5) << GetParam() << " pixel (" << x << "," << y << ")";
            break;
        case Category::MatteNoOverlap:
            // OpenDCX leaks matte colour but cuts alpha correctly.
            EXPECT_LT(da, 1e-5) << GetParam() << " pixel (" << x << "," << y << ")";
            break;
        default: break;
        }
    }
    const char* names[] = {"clean", "log-overlap", "hard-overlap", "matte-no-overlap", "matte-overlap"};
    for (const auto& [cat, n] : count)
        std::printf("[ opendcx  ] %s %-17s %4d pixels, %4d differ by > 1e-5, max difference %.3g\n",
                    GetParam().c_str(), names[int(cat)], n, differ[cat], maxDiff[cat]);
}

INSTANTIATE_TEST_SUITE_P(Files, OpenDcxFlatten,
                         ::testing::Values("dcx_paper_caseA", "dcx_paper_caseB", "dcx_intersection",
                                           "dcx_matte", "dcx_volume_surface", "dcx_random"));

} // namespace
