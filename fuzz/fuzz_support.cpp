#include "fuzz_support.h"

#include <deep/error.h>

#include <tbb/global_control.h>

#include <cstdio>
#include <cstdlib>
#include <memory>
#include <unistd.h>

namespace deepfuzz {

void setUp() {
    static bool done = false;
    if (done) return;
    done = true;
    // Kept for the life of the process: one core (the machine is shared), deterministic runs.
    static std::unique_ptr<tbb::global_control> oneThread =
        std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, 1);
    deep::setLogHandler({});
}

std::string scratchPath(int slot) {
    const char* dir = std::getenv("DEEP_FUZZ_SCRATCH");
    return std::string(dir && *dir ? dir : "/dev/shm") + "/libdeep_fuzz_" +
           std::to_string(long(getpid())) + "_" + std::to_string(slot) + ".exr";
}

std::string writeScratch(const std::uint8_t* data, std::size_t size, int slot) {
    const std::string path = scratchPath(slot);
    FILE* f = std::fopen(path.c_str(), "wb");
    if (!f) require("cannot write the scratch file " + path);
    if (size && std::fwrite(data, 1, size, f) != size) require("short write to " + path);
    std::fclose(f);
    return path;
}

void require(const std::string& brokenInvariant) {
    if (brokenInvariant.empty()) return;
    std::fprintf(stderr, "libdeep fuzz invariant broken: %s\n", brokenInvariant.c_str());
    std::abort();
}

} // namespace deepfuzz
