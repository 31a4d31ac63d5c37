#include <deep/version.h>

#include <string>

namespace deep {

const char* versionString() {
    static const std::string v = std::to_string(kVersionMajor) + "." +
                                 std::to_string(kVersionMinor) + "." +
                                 std::to_string(kVersionPatch);
    return v.c_str();
}

} // namespace deep
