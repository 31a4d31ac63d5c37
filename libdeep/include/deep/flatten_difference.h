// How far apart two deep images are once flattened: the measure collapse() is judged by.
#pragma once

#include <deep/deep_image.h>
#include <deep/run_options.h>

#include <cstddef>
#include <string>
#include <vector>

namespace deep {

struct FlattenDifference {
    /// Per pixel: the largest |a - b| over the compared channels; then over the data window:
    double max = 0.0;  ///< the largest
    double mean = 0.0; ///< the mean over every pixel of the data window
    double p99 = 0.0;  ///< the 99th percentile (the value at rank ceil(0.99 n))
    std::size_t pixels = 0;
    std::size_t differingPixels = 0;   ///< pixels whose difference is not 0
    std::vector<std::string> channels; ///< the channels compared
};

struct FlattenDifferenceOptions {
    std::vector<std::string> channels; ///< empty: every color and alpha channel of `a`
    int threads = 0;                   ///< 0 = all cores
};

/// Flattens both images (analytic, box filter, no depth output) and compares them pixel by
/// pixel over the options' channels. The images must have the same data window and both the
/// channels (Error otherwise). Values the flatten sanitises (docs/robustness.md) are not logged
/// here.
FlattenDifference flattenDifference(const DeepImage& a, const DeepImage& b,
                                    const FlattenDifferenceOptions& options = {});

/// The per-pixel differences flattenDifference() summarises, appended to `errors` in the data
/// window's row order; returns the channels compared. Blocks of rows given in order and then
/// summarised give the figures of the whole image, bit for bit.
std::vector<std::string> appendFlattenDifferences(const DeepImage& a, const DeepImage& b,
                                                  const FlattenDifferenceOptions& options,
                                                  std::vector<double>& errors);
/// flattenDifference()'s figures from per-pixel differences (reorders `errors`).
FlattenDifference summarizeFlattenDifferences(std::vector<double>& errors,
                                              std::vector<std::string> channels);

} // namespace deep
