// libFuzzer target: the impact entry of fuzz/fuzz_entries.h (see there for what it checks).
// Built by fuzz/CMakeLists.txt, run by scripts/fuzz.sh.
#include <cstdio>
#include <cstdlib>

#include "fuzz_entries.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string broken = juggler::fuzz::impact_entry(data, size);
  if (!broken.empty()) {
    std::fprintf(stderr, "fuzz_impact: invariant broken: %s\n", broken.c_str());
    std::abort();
  }
  return 0;
}
