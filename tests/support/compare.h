// Bit-level comparison of two deep images, for round-trip tests.
#pragma once

#include <deep/deep_image.h>

#include <string>

namespace deeptest {

/// Empty when `a` and `b` have the same windows, channels (by name and type), sample counts and
/// the same bits in every per-sample array; otherwise the first difference, in words.
std::string bitDifference(const deep::DeepImage& a, const deep::DeepImage& b);

} // namespace deeptest
