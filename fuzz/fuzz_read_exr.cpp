// libFuzzer target: the EXR reading path (listParts, readDeepImage, readSampleCounts, and a write
// and read back of what reads), as deeptest::checkReading defines it. Any failure must be a
// deep::Error naming the file; a crash, a sanitizer report, another exception, a leak, an
// allocation over libFuzzer's limit or a hang is a finding.
#include "fuzz_cases.h"
#include "fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    deepfuzz::setUp();
    const std::string path = deepfuzz::writeScratch(data, size);
    deepfuzz::require(
        deeptest::checkReading(path, deeptest::fuzzLimits(), deepfuzz::scratchPath(1)));
    return 0;
}
