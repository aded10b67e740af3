#pragma once
// Structure-aware mutations for the fuzz targets (docs/bad_input.md, "Sanitizers and
// fuzzing"): libFuzzer's byte-level mutations rarely build what broke the loaders in the
// reliability review, so fuzz_urdf and fuzz_scenario install a custom mutator
// (LLVMFuzzerCustomMutator) that applies one of these on a third of its calls and
// libFuzzer's own mutation otherwise. tests/test_fuzz_replay.cpp checks that each one
// builds the input it is meant to build, and that the entry refuses it for that reason.
//
//   urdf      kAttributeFlood  up to 200 attributes added to one start tag (unique names,
//                              or one name repeated: TinyXML's duplicate check)
//             kDuplicateTag    an element or empty tag repeated (a second <robot>, a
//                              link or joint defined twice, two <inertial>)
//             kElementFlood    up to 5,000 copies of an empty element
//   scenario  kDuplicateKey    a "key: value" line repeated (a duplicate YAML key)
//             kSecondDocument  "---" and part of the text appended (a second document)
//             kLongList        a flow list of up to 20,000 numbers as a value
//
// Header-only (inline), like fuzz_entries.h. Deterministic in `seed`.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

namespace juggler::fuzz {

enum class Mutation : int { kAttributeFlood, kDuplicateTag, kElementFlood, kDuplicateKey, kSecondDocument, kLongList };

/// A small deterministic generator (xorshift32 from the seed times 2^32 / phi, made odd).
struct Rng {
  std::uint32_t s;
  explicit Rng(std::uint32_t seed) : s(static_cast<std::uint32_t>(seed * 2654435761u) | 1u) {}
  std::uint32_t next() {
    s ^= s << 13;
    s ^= s >> 17;
    s ^= s << 5;
    return s;
  }
  std::size_t below(std::size_t n) { return n ? next() % n : 0; }
};

namespace detail {

inline bool name_start(char c) { return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || c == '_'; }

/// Offsets of the start and empty tags "<name ...>" (not "</", "<!", "<?").
inline std::vector<std::size_t> tags(const std::string& t) {
  std::vector<std::size_t> out;
  for (std::size_t i = 0; i + 1 < t.size(); ++i)
    if (t[i] == '<' && name_start(t[i + 1])) out.push_back(i);
  return out;
}

/// Offsets of the lines that look like "key: value" (a letter, then ':' before the end).
inline std::vector<std::size_t> key_lines(const std::string& t) {
  std::vector<std::size_t> out;
  std::size_t i = 0;
  while (i < t.size()) {
    const std::size_t nl = t.find('\n', i);
    const std::size_t end = nl == std::string::npos ? t.size() : nl;
    std::size_t k = i;
    while (k < end && t[k] == ' ') ++k;
    if (k < end && name_start(t[k])) {
      const std::size_t colon = t.find(':', k);
      if (colon < end) out.push_back(i);
    }
    i = end + 1;
  }
  return out;
}

}  // namespace detail

/// Applies `m` to `text` (unchanged when it has nothing to apply it to); the result is
/// cut to max_size bytes.
inline void mutate_structure(std::string& text, Mutation m, std::uint32_t seed, std::size_t max_size) {
  Rng rng(seed);
  switch (m) {
    case Mutation::kAttributeFlood: {
      const auto at = detail::tags(text);
      if (at.empty()) break;
      std::size_t i = at[rng.below(at.size())] + 1;
      while (i < text.size() && text[i] != ' ' && text[i] != '/' && text[i] != '>') ++i;
      const std::size_t n = 1 + rng.below(200);
      const bool repeat = rng.below(2) == 0;
      std::string add;
      for (std::size_t k = 0; k < n; ++k) add += " f" + std::to_string(repeat ? 0 : k) + "=\"" + std::to_string(k) + "\"";
      text.insert(i, add);
      break;
    }
    case Mutation::kDuplicateTag: {
      const auto at = detail::tags(text);
      if (at.empty()) break;
      // The element (up to the first matching end tag) or the empty tag, copied after itself.
      const std::size_t i = at[rng.below(at.size())];
      const std::size_t gt = text.find('>', i);
      if (gt == std::string::npos) break;
      std::size_t end = gt + 1;
      if (text[gt - 1] != '/') {
        std::size_t k = i + 1;
        while (k < gt && text[k] != ' ' && text[k] != '>' && text[k] != '/') ++k;
        const std::string close = "</" + text.substr(i + 1, k - i - 1) + ">";
        const std::size_t c = text.find(close, gt);
        if (c != std::string::npos) end = c + close.size();
      }
      text.insert(end, text.substr(i, end - i));
      break;
    }
    case Mutation::kElementFlood: {
      const auto at = detail::tags(text);
      if (at.empty()) break;
      const std::size_t i = at[rng.below(at.size())];
      const std::size_t gt = text.find('>', i);
      if (gt == std::string::npos) break;
      std::string add;
      const std::size_t n = 1 + rng.below(5000);
      for (std::size_t k = 0; k < n && add.size() < max_size; ++k) add += "<e/>";
      text.insert(gt + 1, add);
      break;
    }
    case Mutation::kDuplicateKey: {
      const auto at = detail::key_lines(text);
      if (at.empty()) break;
      const std::size_t i = at[rng.below(at.size())];
      std::size_t nl = text.find('\n', i);
      nl = nl == std::string::npos ? text.size() : nl;
      std::string line = text.substr(i, nl - i);
      if (rng.below(2) == 0) {  // the same key, another value
        const std::size_t colon = line.find(':');
        line = line.substr(0, colon + 1) + " " + std::to_string(rng.below(1000));
      }
      text.insert(nl == text.size() ? nl : nl + 1, nl == text.size() ? "\n" + line : line + "\n");
      break;
    }
    case Mutation::kSecondDocument: {
      const std::size_t cut = rng.below(text.size() + 1);
      if (!text.empty() && text.back() != '\n') text += '\n';
      text += "---\n" + text.substr(0, cut);
      break;
    }
    case Mutation::kLongList: {
      const auto at = detail::key_lines(text);
      if (at.empty()) break;
      const std::size_t i = at[rng.below(at.size())];
      const std::size_t colon = text.find(':', i);
      std::size_t nl = text.find('\n', colon);
      nl = nl == std::string::npos ? text.size() : nl;
      std::string list = " [";
      const std::size_t n = 1 + rng.below(20000);
      for (std::size_t k = 0; k < n && list.size() < max_size; ++k) list += (k ? ",0" : "0");
      text.replace(colon + 1, nl - colon - 1, list + "]");
      break;
    }
  }
  if (text.size() > max_size) text.resize(max_size);
}

/// The structural mutation a custom mutator applies for `seed`, for a target
/// ("urdf" or "scenario").
inline Mutation pick_mutation(const char* target, std::uint32_t seed) {
  const bool urdf = target[0] == 'u';
  const int k = static_cast<int>((seed >> 8) % 3);
  if (urdf) return k == 0 ? Mutation::kAttributeFlood : k == 1 ? Mutation::kDuplicateTag : Mutation::kElementFlood;
  return k == 0 ? Mutation::kDuplicateKey : k == 1 ? Mutation::kSecondDocument : Mutation::kLongList;
}

/// The custom mutator of a target (fuzz_urdf, fuzz_scenario): one call in three a
/// structural mutation above, the others libFuzzer's own (`fallback`, LLVMFuzzerMutate).
inline std::size_t custom_mutate(const char* target, std::uint8_t* data, std::size_t size, std::size_t max_size,
                                 unsigned int seed,
                                 std::size_t (*fallback)(std::uint8_t*, std::size_t, std::size_t)) {
  if (seed % 3 != 0) return fallback(data, size, max_size);
  std::string text(reinterpret_cast<const char*>(data), size);
  mutate_structure(text, pick_mutation(target, seed), seed, max_size);
  std::memcpy(data, text.data(), text.size());
  return text.size();
}

}  // namespace juggler::fuzz
