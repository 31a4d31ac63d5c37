// The deeptools_oiio module (oiio/), loaded on first use: tools that only read and write EXR
// never load OpenImageIO, whose ~250 shared libraries cost ~0.5 s of dynamic loading per start.
#pragma once

#include "oiio/deeptools_oiio.h"

#include <string>

namespace deeptools {

/// The module's entry points.
struct OiioModule {
    int (*readFlat)(const char*, DeeptoolsAllocate, void*, char*, size_t) = nullptr;
    int (*writeDisplay)(const char*, const DeeptoolsFlatView*, int, int, char*, size_t) = nullptr;
};

/// Loads the module on the first call (thread-safe) from the executable's folder (build tree) or
/// from the install tree's library folder beside it. Throws deep::Error starting with `forPath`
/// (the file that needs OpenImageIO) when the module or one of its symbols is missing or is of
/// another interface version.
const OiioModule& oiioModule(const std::string& forPath);

} // namespace deeptools
