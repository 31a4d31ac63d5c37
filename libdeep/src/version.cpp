#include <deep/version.h>

namespace deep {

const char* versionString() { return "0.1.0"; }

} // namespace deep
