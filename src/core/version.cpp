// The version string comes from CMake's project(VERSION ...) (see CMakeLists.txt).
#include "juggler/core/version.h"

namespace juggler {
const char* version() { return JUGGLER_VERSION_STRING; }
}  // namespace juggler
