// The checks the libFuzzer targets (fuzz/) make on one input, shared with the gtest that replays
// the kept corpus (tests/corpus_test.cpp), so a kept crasher is tested exactly as it was found.
// No gtest here: every check returns the first broken invariant in words, or "" when all hold.
#pragma once

#include <deep/deep_image.h>
#include <deep/exr_io.h>

#include <cstddef>
#include <cstdint>
#include <string>

namespace deeptest {

/// Limits a fuzz input may use: small enough that an allocation the limits do not bound stands
/// out against libFuzzer's -malloc_limit_mb, and that one input stays fast.
deep::ReadLimits fuzzLimits();

/// fuzz_read_exr: lists the parts of the file at `path`, reads every part (up to 4) with
/// readDeepImage and readSampleCounts, one thread, `limits`; an image that reads is written to
/// `scratch` and read back, which must give the same bits. Every failure must be a deep::Error
/// naming the file. Other exceptions propagate (libFuzzer and gtest both report them).
std::string checkReading(const std::string& path, const deep::ReadLimits& limits,
                         const std::string& scratch);

/// fuzz_flatten_merge's image from bytes that are not an EXR file: width and height 1..8, a
/// channel set, a data window origin, then per pixel 0..5 samples whose depths, masks, flags and
/// values come from the bytes (mostly ordinary numbers, often NaN, infinities, negative or huge
/// alphas, reversed depths, denormals and raw bit patterns).
deep::DeepImage byteImage(const std::uint8_t* data, std::size_t size);

/// fuzz_flatten_merge's checks on one image (one thread): flatten (analytic, numeric, a wide
/// filter, legacy), merge with a shifted copy both ways round (same bits, every sample kept),
/// merge --tidy, holdout by the copy, each flattened. Flattened values must hold no NaN and
/// alphas must be in [0, 1]. `choice` picks the numeric steps, filter and shift.
std::string checkOperations(const deep::DeepImage& image, std::uint8_t choice);

/// True when the bytes start with OpenEXR's magic number.
bool isExr(const std::uint8_t* data, std::size_t size);

} // namespace deeptest
