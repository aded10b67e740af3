#pragma once
// The one status pattern of the library (KDL's sign convention), shared by every module:
//
//   0   ok
//   > 0 degraded but usable (the result is valid; the value says what fell short)
//   < 0 failure (the result must not be used)
//
// A status says how good a result is, and only that. An outcome that is neither a
// degradation nor a failure (converged by this or that test, stopped at an event, the
// last impact reached, a new estimation window) is kOk with the detail in a field of the
// result, never a code of its own (docs/architecture.md, "Statuses").
//
// A module declares its status enum by hand (each enumerator with its doc comment), then
// its names with one macro in the same namespace:
//
//   enum class FooStatus : int { kOk = 0, kSlow = 1, kBadInput = -1 };
//   JUGGLER_STATUS_NAMES(FooStatus,
//       JUGGLER_STATUS_ROW(kOk, "ok"),
//       JUGGLER_STATUS_ROW(kSlow, "slow: ..."),
//       JUGGLER_STATUS_ROW(kBadInput, "bad input: ..."));
//
// which defines the name table kFooStatusNames (each row: value, C++ name, text), marks
// FooStatus as a status enum, defines to_string(FooStatus) and brings juggler::usable /
// is_ok / is_degraded / is_failure into the module's namespace. The table is checked at
// compile time: every code once, from the lowest to the highest without a gap, kOk = 0
// among them. JUGGLER_ENUM_NAMES is the same for an enum that is not a status (names and
// to_string only, e.g. sim::FrameFate).
#include <cstddef>
#include <type_traits>
#include <utility>

namespace juggler {

/// One row of a status enum's name table.
template <typename E>
struct StatusName {
  E value;
  const char* id;    ///< the C++ enumerator ("kOk"); the Python names derive from it
  const char* text;  ///< what to_string says
};

namespace status_detail {
// The tag JUGGLER_STATUS_NAMES declares beside a status enum (found by argument-dependent
// lookup, so the macro works inside the module's namespace); everything else gets this.
std::false_type juggler_status_enum_tag(...);
template <typename E>
using status_enum_tag_t = decltype(juggler_status_enum_tag(std::declval<E>()));
}  // namespace status_detail

/// Marks an enum as a status enum with the sign convention above.
template <typename E>
struct is_status_enum : status_detail::status_enum_tag_t<E> {};
template <typename E>
inline constexpr bool is_status_enum_v = is_status_enum<E>::value;

/// The text of `s` in `table`, or "unknown status" for a value the table lacks.
template <typename E, std::size_t N>
constexpr const char* status_name(const StatusName<E> (&table)[N], E s) {
  for (std::size_t i = 0; i < N; ++i)
    if (table[i].value == s) return table[i].text;
  return "unknown status";
}

/// The table lists each code once, from its lowest to its highest without a gap, and 0
/// among them (checked by JUGGLER_STATUS_NAMES at compile time).
template <typename E, std::size_t N>
constexpr bool status_table_well_formed(const StatusName<E> (&table)[N]) {
  int lo = static_cast<int>(table[0].value), hi = lo;
  for (std::size_t i = 0; i < N; ++i) {
    const int v = static_cast<int>(table[i].value);
    lo = v < lo ? v : lo;
    hi = v > hi ? v : hi;
    for (std::size_t k = 0; k < i; ++k)
      if (table[k].value == table[i].value) return false;
  }
  return lo <= 0 && hi >= 0 && static_cast<std::size_t>(hi - lo + 1) == N;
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

/// One row of JUGGLER_STATUS_NAMES / JUGGLER_ENUM_NAMES: the enumerator and its text.
#define JUGGLER_STATUS_ROW(id, text) {Enum_::id, #id, text}

/// Names of the enum E (declared just before, in the same namespace): the table kENames,
/// to_string(E), and a compile-time check of the table (see the file comment).
#define JUGGLER_ENUM_NAMES(E, ...)                                                           \
  struct E##NameRows {                                                                       \
    using Enum_ = E;                                                                         \
    static constexpr ::juggler::StatusName<E> rows[] = {__VA_ARGS__};                        \
  };                                                                                         \
  inline constexpr const auto& k##E##Names = E##NameRows::rows;                              \
  inline const char* to_string(E s) { return ::juggler::status_name(k##E##Names, s); }      \
  static_assert(::juggler::status_table_well_formed(k##E##Names),                            \
                #E ": the name table must list every code once, lowest to highest, 0 among them")

/// As JUGGLER_ENUM_NAMES, and E is a status enum (usable, is_ok, is_degraded, is_failure).
#define JUGGLER_STATUS_NAMES(E, ...)                                       \
  JUGGLER_ENUM_NAMES(E, __VA_ARGS__);                                      \
  constexpr ::std::true_type juggler_status_enum_tag(E) { return {}; }     \
  using ::juggler::usable;                                                 \
  using ::juggler::is_ok;                                                  \
  using ::juggler::is_degraded;                                            \
  using ::juggler::is_failure
