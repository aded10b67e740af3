// libFuzzer target: the scenario entry of fuzz/fuzz_entries.h (see there for what it checks).
// Built by fuzz/CMakeLists.txt, run by scripts/fuzz.sh.
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "fuzz_entries.h"
#include "mutators.h"

// libFuzzer's own mutation, for the calls the structural mutations leave to it.
extern "C" std::size_t LLVMFuzzerMutate(std::uint8_t* data, std::size_t size, std::size_t max_size);

// One call in three: a structural mutation of fuzz/mutators.h (here: duplicate keys, a
// second document, long lists).
extern "C" std::size_t LLVMFuzzerCustomMutator(std::uint8_t* data, std::size_t size, std::size_t max_size,
                                               unsigned int seed) {
  return juggler::fuzz::custom_mutate("scenario", data, size, max_size, seed, &LLVMFuzzerMutate);
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string broken = juggler::fuzz::scenario_entry(data, size);
  if (!broken.empty()) {
    std::fprintf(stderr, "fuzz_scenario: invariant broken: %s\n", broken.c_str());
    std::abort();
  }
  return 0;
}
