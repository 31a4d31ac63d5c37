#include "oiio_module.h"

#include <deep/error.h>

#include <dlfcn.h>

#include <filesystem>
#include <mutex>

namespace deeptools {
namespace {

// Set by tools/CMakeLists.txt: the module's file name and its folder relative to the installed
// executables' folder.
#ifndef DEEPTOOLS_OIIO_MODULE_NAME
#define DEEPTOOLS_OIIO_MODULE_NAME "libdeeptools_oiio.so"
#endif
#ifndef DEEPTOOLS_OIIO_INSTALL_RELDIR
#define DEEPTOOLS_OIIO_INSTALL_RELDIR "../lib/libdeep"
#endif

std::filesystem::path executableFolder() {
    std::error_code ec;
    const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
    return ec ? std::filesystem::path() : exe.parent_path();
}

template <typename F>
void bindSymbol(void* handle, const char* name, const std::string& where, F& out) {
    void* symbol = ::dlsym(handle, name);
    if (!symbol) throw deep::Error(where + " lacks the symbol " + name);
    out = reinterpret_cast<F>(symbol);
}

OiioModule load(const std::string& forPath) {
    const std::string what = forPath + ": the OpenImageIO module (for PNG/TIFF/JPEG and non-EXR "
                                       "images) ";
    const std::filesystem::path dir = executableFolder();
    std::string tried;
    void* handle = nullptr;
    std::string where;
    for (const std::filesystem::path& candidate :
         {dir / DEEPTOOLS_OIIO_MODULE_NAME,
          (dir / DEEPTOOLS_OIIO_INSTALL_RELDIR / DEEPTOOLS_OIIO_MODULE_NAME).lexically_normal()}) {
        if (!std::filesystem::exists(candidate)) {
            tried += (tried.empty() ? "" : ", ") + candidate.string();
            continue;
        }
        handle = ::dlopen(candidate.c_str(), RTLD_NOW | RTLD_LOCAL);
        where = candidate.string();
        if (!handle) {
            const char* reason = ::dlerror();
            throw deep::Error(what + where + " cannot be loaded: " + (reason ? reason : "?"));
        }
        break;
    }
    if (!handle) throw deep::Error(what + "is not installed (looked for " + tried + ")");
    where = what + where;
    int (*abi)() = nullptr;
    bindSymbol(handle, "deeptools_oiio_abi", where, abi);
    if (abi() != DEEPTOOLS_OIIO_ABI)
        throw deep::Error(where + " has interface version " + std::to_string(abi()) +
                          ", expected " + std::to_string(DEEPTOOLS_OIIO_ABI));
    OiioModule m;
    bindSymbol(handle, "deeptools_oiio_read_flat", where, m.readFlat);
    bindSymbol(handle, "deeptools_oiio_write_display", where, m.writeDisplay);
    return m; // the handle stays open for the life of the process
}

} // namespace

const OiioModule& oiioModule(const std::string& forPath) {
    static std::mutex mutex;
    static OiioModule module;
    static bool loaded = false;
    std::lock_guard<std::mutex> lock(mutex);
    if (!loaded) {
        module = load(forPath);
        loaded = true;
    }
    return module;
}

} // namespace deeptools
