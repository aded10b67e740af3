# A user's project: finds the installed (or build-tree) juggler package and links it.
cmake_minimum_required(VERSION 3.16)
project(juggler_consumer LANGUAGES CXX)
find_package(juggler CONFIG REQUIRED)
add_executable(juggler_consumer main.cpp)
target_link_libraries(juggler_consumer PRIVATE juggler::juggler)
target_compile_definitions(juggler_consumer PRIVATE JUGGLER_PACKAGE_VERSION="${juggler_VERSION}")
# A robot's program: the runtime alone (no simulator, no yaml-cpp; docs/runtime.md).
add_executable(juggler_runtime_consumer runtime_main.cpp)
target_link_libraries(juggler_runtime_consumer PRIVATE juggler::runtime)
