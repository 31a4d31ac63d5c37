// libFuzzer target: the operations on decoded images (flatten, merge, tidy, holdout), as
// deeptest::checkOperations defines them. An input that starts with the OpenEXR magic number is
// decoded with readDeepImage (the seeds are EXR files); any other input is a compact image
// description (deeptest::byteImage) whose values come straight from the bytes, so NaN,
// infinities, out-of-range alphas, reversed depths and denormals all occur.
#include "fuzz_cases.h"
#include "fuzz_support.h"

#include <deep/error.h>

#include <optional>

namespace {

std::optional<deep::DeepImage> decode(const std::uint8_t* data, std::size_t size) {
    if (!deeptest::isExr(data, size)) return deeptest::byteImage(data, size);
    deep::ReadOptions ro;
    ro.threads = 1;
    ro.limits = deeptest::fuzzLimits();
    ro.limits.maxPixels = 1u << 14; // keeps a wide filter, tidy and holdout fast under ASan
    ro.limits.maxTotalSamples = 1u << 14;
    ro.limits.maxSamplesPerPixel = 64; // the operations' cost grows faster than linearly in it
    try {
        return deep::readDeepImage(deepfuzz::writeScratch(data, size), ro);
    } catch (const deep::Error&) {
        return std::nullopt; // the read path is fuzz_read_exr's job
    }
}

} // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    deepfuzz::setUp();
    try {
        const std::optional<deep::DeepImage> image = decode(data, size);
        if (!image || image->pixelCount() == 0) return 0;
        deepfuzz::require(deeptest::checkOperations(*image, size ? data[size - 1] : 0));
    } catch (const deep::Error&) {
        // A refusal with a reason is a correct answer.
    }
    return 0;
}
