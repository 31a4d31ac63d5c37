#include "test_data.h"

#include <deep/exr_io.h>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <unistd.h>

namespace fs = std::filesystem;

namespace deeptest {

std::string sharedData(const std::string& relative) {
    return relative.empty() ? std::string(DEEP_SHARED_DATA)
                            : std::string(DEEP_SHARED_DATA) + "/" + relative;
}

namespace {

// Removes the scratch folders of this process when it exits normally (a crash leaves them).
struct ScratchFolders {
    std::vector<fs::path> paths;
    ~ScratchFolders() {
        std::error_code ec;
        for (const auto& p : paths) fs::remove_all(p, ec);
    }
};

} // namespace

std::string scratchDir(const std::string& name) {
    // One folder per process: ctest runs the tests of one binary in parallel, and several build
    // trees run tests at the same time, all in the same temporary folder.
    static ScratchFolders folders;
    fs::path p =
        fs::temp_directory_path() / ("deep_test_" + std::to_string(::getpid()) + "_" + name);
    fs::remove_all(p);
    fs::create_directories(p);
    if (std::find(folders.paths.begin(), folders.paths.end(), p) == folders.paths.end())
        folders.paths.push_back(p);
    return p.string();
}

std::vector<std::string> goodDeepFiles() {
    std::vector<std::string> files;
    for (const char* dir : {"openexr", "openexr-images", "oiio", "exrflatten", "opendcx"}) {
        const fs::path d = fs::path(sharedData(dir));
        if (!fs::is_directory(d)) continue;
        for (const auto& e : fs::directory_iterator(d))
            if (e.path().extension() == ".exr") files.push_back(e.path().string());
    }
    std::sort(files.begin(), files.end());
    return files;
}

std::vector<std::string> damagedFiles() {
    std::vector<std::string> files;
    const fs::path d = fs::path(sharedData("damaged"));
    if (fs::is_directory(d))
        for (const auto& e : fs::directory_iterator(d))
            if (e.is_regular_file() && e.path().extension() != ".rst")
                files.push_back(e.path().string());
    std::sort(files.begin(), files.end());
    return files;
}

std::vector<DeepPart> goodDeepParts() {
    std::vector<DeepPart> parts;
    for (const auto& f : goodDeepFiles())
        for (const auto& p : deep::listParts(f))
            if (p.deep) parts.push_back({f, p.index});
    return parts;
}

std::string deepPartName(const DeepPart& p) {
    std::string n = fs::path(p.file).stem().string() + "_part" + std::to_string(p.part);
    for (auto& ch : n)
        if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
    return n;
}

} // namespace deeptest
