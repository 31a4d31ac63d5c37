// Where the tests find third-party files and put scratch files.
#pragma once

#include <string>
#include <vector>

namespace deeptest {

/// ../shared/data (read only).
std::string sharedData(const std::string& relative = "");
/// A fresh scratch folder for one test: $TMPDIR/deep_test_<pid>_<name>, removed at exit.
std::string scratchDir(const std::string& name);
/// Every deep EXR under the shared data folders that hold good files.
std::vector<std::string> goodDeepFiles();
/// One deep part of a shared file, for parameterised tests.
struct DeepPart {
    std::string file;
    int part = 0;
};
/// Every deep part of every goodDeepFiles() file.
std::vector<DeepPart> goodDeepParts();
/// A gtest-safe name for a DeepPart: "stem_partN".
std::string deepPartName(const DeepPart& p);

/// Every file in damaged/.
std::vector<std::string> damagedFiles();

} // namespace deeptest
