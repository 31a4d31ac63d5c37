// Library version.
#pragma once

namespace deep {

constexpr int kVersionMajor = 0;
constexpr int kVersionMinor = 1;
constexpr int kVersionPatch = 0;

/// "0.1.0"
const char* versionString();

} // namespace deep
