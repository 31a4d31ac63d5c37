// Regression tests for what the fuzzers found: every input kept in tests/corpus/<fuzzer>/ (the
// minimised crashers, leaks, oversized allocations and hangs of docs/robustness.md) goes through
// the same checks as in the fuzzer (tests/support/fuzz_cases.h): a deep::Error naming the file or
// success, every invariant holding, no crash.
#include "fuzz_cases.h"
#include "test_data.h"

#include <deep/error.h>
#include <deep/exr_io.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>

namespace fs = std::filesystem;

namespace {

std::vector<std::string> corpus(const std::string& fuzzer) {
    std::vector<std::string> files;
    const fs::path dir = fs::path(DEEP_SOURCE_DIR) / "tests" / "corpus" / fuzzer;
    if (fs::is_directory(dir))
        for (const auto& e : fs::directory_iterator(dir))
            if (e.is_regular_file() && e.path().extension() != ".md")
                files.push_back(e.path().string());
    std::sort(files.begin(), files.end());
    return files;
}

std::vector<std::uint8_t> slurp(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    return std::vector<std::uint8_t>(std::istreambuf_iterator<char>(in),
                                     std::istreambuf_iterator<char>());
}

TEST(Corpus, ReadingInputsAreRefusedOrReadCleanly) {
    const std::string scratch = deeptest::scratchDir("corpus_read") + "/roundtrip.exr";
    const auto files = corpus("fuzz_read_exr");
    for (const std::string& f : files) {
        std::cout << "[ corpus   ] " << fs::path(f).filename().string() << std::endl;
        // With the fuzzer's limits and with the defaults (a 24 GB machine's).
        EXPECT_EQ(deeptest::checkReading(f, deeptest::fuzzLimits(), scratch), "") << f;
        EXPECT_EQ(deeptest::checkReading(f, deep::ReadLimits{}, scratch), "") << f;
    }
    RecordProperty("inputs", int(files.size()));
}

TEST(Corpus, OperationInputsKeepEveryInvariant) {
    const std::string dir = deeptest::scratchDir("corpus_ops");
    const auto files = corpus("fuzz_flatten_merge");
    for (const std::string& f : files) {
        std::cout << "[ corpus   ] " << fs::path(f).filename().string() << std::endl;
        const std::vector<std::uint8_t> bytes = slurp(f);
        const std::uint8_t choice = bytes.empty() ? 0 : bytes.back();
        try {
            if (!deeptest::isExr(bytes.data(), bytes.size())) {
                EXPECT_EQ(deeptest::checkOperations(deeptest::byteImage(bytes.data(), bytes.size()),
                                                    choice),
                          "")
                    << f;
                continue;
            }
            deep::ReadOptions ro;
            ro.limits = deeptest::fuzzLimits();
            const deep::DeepImage image = deep::readDeepImage(f, ro);
            if (image.pixelCount()) EXPECT_EQ(deeptest::checkOperations(image, choice), "") << f;
        } catch (const deep::Error& e) {
            EXPECT_NE(std::string(e.what()), "") << f; // a refusal with a reason
        }
    }
    RecordProperty("inputs", int(files.size()));
}

} // namespace
