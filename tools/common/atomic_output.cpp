#include "atomic_output.h"

#include <deep/error.h>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <sys/stat.h>
#include <unistd.h>

namespace fs = std::filesystem;

namespace deeptools {
namespace {

bool sameFile(const std::string& a, const std::string& b) {
    struct stat sa {}, sb {};
    if (::stat(a.c_str(), &sa) != 0 || ::stat(b.c_str(), &sb) != 0) return false;
    return sa.st_dev == sb.st_dev && sa.st_ino == sb.st_ino;
}

} // namespace

void checkOutput(const std::string& output, const std::vector<std::string>& inputs, bool force) {
    for (const auto& in : inputs)
        if (in == output || sameFile(in, output))
            throw deep::Error(output + ": the output is also an input; refusing to overwrite it");
    std::error_code ec;
    if (fs::exists(output, ec) && !force)
        throw deep::Error(output + ": already exists (use --force to overwrite it)");
    const fs::path parent = fs::path(output).parent_path();
    if (!parent.empty() && !fs::is_directory(parent, ec))
        throw deep::Error(output + ": folder " + parent.string() + " does not exist");
}

void writeAtomically(const std::string& output, const std::function<void(const std::string&)>& write) {
    static std::atomic<unsigned> counter{0};
    const fs::path target(output);
    const fs::path dir = target.parent_path().empty() ? fs::path(".") : target.parent_path();
    const std::string temp = (dir / ("." + target.stem().string() + ".tmp" +
                                     std::to_string(::getpid()) + "-" + std::to_string(counter++) +
                                     target.extension().string())).string();
    try {
        try {
            write(temp);
        } catch (const deep::Error& e) {
            // Name the output the user asked for, not the temporary file.
            std::string m = e.what();
            for (auto at = m.find(temp); at != std::string::npos; at = m.find(temp))
                m.replace(at, temp.size(), output);
            throw deep::Error(m);
        }
        if (std::rename(temp.c_str(), output.c_str()) != 0)
            throw deep::Error(output + ": cannot rename the finished output into place: " +
                              std::strerror(errno));
    } catch (...) {
        std::remove(temp.c_str());
        throw;
    }
}

} // namespace deeptools
