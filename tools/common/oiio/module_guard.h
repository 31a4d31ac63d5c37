// Inside the deeptools_oiio module: the export marker and the guard that turns every C++
// exception into a return code and a message, so none crosses the C interface.
#pragma once

#include "deeptools_oiio.h"

#include <algorithm>
#include <cstring>
#include <exception>
#include <new>
#include <string>

#define DEEPTOOLS_OIIO_EXPORT extern "C" __attribute__((visibility("default")))

namespace deeptools_oiio {

/// Thrown when the caller's allocate callback declined; the caller keeps the reason.
struct Aborted {};

inline void copyMessage(const std::string& message, char* error, size_t size) {
    if (!error || size == 0) return;
    const size_t n = std::min(message.size(), size - 1);
    std::memcpy(error, message.data(), n);
    error[n] = '\0';
}

/// Runs `body`; any exception becomes DEEPTOOLS_OIIO_FAILED with its message (prefixed with
/// `path` when it does not already name it) in `error`.
template <typename Body>
int guarded(const char* path, char* error, size_t size, Body&& body) {
    const std::string prefix = std::string(path ? path : "") + ": ";
    try {
        body();
        return DEEPTOOLS_OIIO_OK;
    } catch (const Aborted&) {
        return DEEPTOOLS_OIIO_ABORTED;
    } catch (const std::bad_alloc&) {
        copyMessage(prefix + "out of memory", error, size);
    } catch (const std::exception& e) {
        const std::string m = e.what();
        copyMessage(m.compare(0, prefix.size(), prefix) == 0 ? m : prefix + m, error, size);
    } catch (...) {
        copyMessage(prefix + "unknown error in the OpenImageIO module", error, size);
    }
    return DEEPTOOLS_OIIO_FAILED;
}

} // namespace deeptools_oiio
