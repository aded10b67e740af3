#pragma once
// The library's version, the one CMake's project() declares (and the package's
// jugglerConfigVersion.cmake checks).
namespace juggler {
/// "major.minor.patch", compiled into juggler::core.
const char* version();
}  // namespace juggler
