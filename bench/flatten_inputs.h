// Generated deep images for bench_flatten: fixed seed, same size and sample count as a typical
// render (1024 x 576, 8 samples a pixel), each stressing one path of flatten().
#pragma once

#include <deep/deep_image.h>

#include <cstdint>
#include <string>
#include <vector>

namespace bench {

enum class Scene {
    Legacy,            ///< mask 0, flags 0, disjoint depths (what an OpenEXR 2.0 renderer writes)
    MaskedAllFull,     ///< the Legacy samples with every mask full, half of them hard surfaces
    MaskedNoOverlap,   ///< the Legacy depths with partial masks (halves, quarters, random bits)
    MaskedOverlapping, ///< partial masks, intersecting hard surfaces and volumes through them
    VolumesOverlapping ///< legacy volumes whose depth ranges overlap (OpenImageIO gets these wrong)
};

const std::vector<Scene>& allScenes();
/// "legacy", "masked_all_full", "masked_no_overlap", "masked_overlapping", "volumes_overlapping".
std::string sceneName(Scene s);

/// Channels R, G, B, A (HALF in a file, float in memory), samples sorted by (Z, ZBack).
deep::DeepImage makeScene(Scene s, int width = 1024, int height = 576, int samplesPerPixel = 8,
                          std::uint64_t seed = 20240601);

/// The accuracy set of the numeric-vs-analytic trade: every pixel holds 2 to 8 samples whose
/// depth ranges overlap. Rows alternate between hard-surface-only pixels (even rows) and mixed
/// pixels (odd rows: hard surfaces, volumes and point samples, some with partial masks).
deep::DeepImage makeAccuracySet(int width, int height, std::uint64_t seed = 7);

/// Everything flatten() must survive, for before/after bit comparisons: unsorted samples, 0 to 12
/// a pixel, every flag combination (additive with partial counts too), masks 0, full, partial and
/// scattered, coincident, reversed, point, NaN and infinite depths, NaN and out-of-range values.
/// Channels R, G, B, A, AR (R composites under AR: two alpha groups) and a UINT "id".
deep::DeepImage makeEdgeCaseSet(int width, int height, std::uint64_t seed = 99);

/// One pixel of `n` samples that all overlap in depth (fronts 0.001 apart, each 1000 deep), R 0.01,
/// A 0.02: volumes, or hard surfaces (`hard`, always masked); random masks (never empty) when
/// `hard` or `masked`, else no masks. Fixed seed: the pixel of bench_work_limits and
/// bench_overlap_pixel.
deep::DeepImage makeOverlapPixel(int n, bool hard, bool masked);

} // namespace bench
