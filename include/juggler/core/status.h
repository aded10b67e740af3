#pragma once
// The one status pattern of the library (KDL's sign convention), shared by every module:
//
//   0   ok
//   > 0 degraded but usable (the result is valid; the value says what fell short)
//   < 0 failure (the result must not be used)
//
// A module declares its status enum, a name table and the trait that marks it:
//
//   enum class FooStatus : int { kOk = 0, kSlow = 1, kBadInput = -1 };
//   inline constexpr StatusName<FooStatus> kFooStatusNames[] = {
//       {FooStatus::kOk, "ok"}, {FooStatus::kSlow, "slow: ..."}, {FooStatus::kBadInput, "bad input: ..."}};
//   template <> struct is_status_enum<FooStatus> : std::true_type {};
//   inline const char* to_string(FooStatus s) { return status_name(kFooStatusNames, s); }
//
// and gets juggler::usable / is_ok / is_degraded / is_failure for it (brought into the
// module's namespace with `using juggler::usable;` where callers qualify them).
#include <cstddef>
#include <type_traits>

namespace juggler {

/// Marks an enum as a status enum with the sign convention above.
template <typename E>
struct is_status_enum : std::false_type {};
template <typename E>
inline constexpr bool is_status_enum_v = is_status_enum<E>::value;

/// One row of a status enum's name table.
template <typename E>
struct StatusName {
  E value;
  const char* text;
};

/// The text of `s` in `table`, or "unknown status" for a value the table lacks.
template <typename E, std::size_t N>
constexpr const char* status_name(const StatusName<E> (&table)[N], E s) {
  for (std::size_t i = 0; i < N; ++i)
    if (table[i].value == s) return table[i].text;
  return "unknown status";
}

/// The result may be used (ok or degraded).
template <typename E, std::enable_if_t<is_status_enum_v<E>, int> = 0>
constexpr bool usable(E s) {
  return static_cast<int>(s) >= 0;
}
template <typename E, std::enable_if_t<is_status_enum_v<E>, int> = 0>
constexpr bool is_ok(E s) {
  return static_cast<int>(s) == 0;
}
template <typename E, std::enable_if_t<is_status_enum_v<E>, int> = 0>
constexpr bool is_degraded(E s) {
  return static_cast<int>(s) > 0;
}
template <typename E, std::enable_if_t<is_status_enum_v<E>, int> = 0>
constexpr bool is_failure(E s) {
  return static_cast<int>(s) < 0;
}

}  // namespace juggler
