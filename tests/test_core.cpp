// The core module: constants, the Validator's messages (core/validate.h) and the status
// pattern (core/status.h): the macro's name table, status_name, the sign predicates.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include <juggler/core/status.h>
#include <juggler/core/types.h>
#include <juggler/core/validate.h>

namespace {

TEST(Core, GravityConstant) { EXPECT_DOUBLE_EQ(juggler::kGravity, 9.81); }

// The message of the exception f throws (empty when it does not throw).
template <typename F>
std::string message_of(F&& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(Validator, MessagesNameOwnerFieldValueAndRange) {
  const juggler::Validator v("FooOptions");
  EXPECT_EQ(message_of([&] { v.range("gain", 2e3, 0.0, 1e3, "a gain in [0, 1000] 1/s"); }),
            "FooOptions.gain = 2000: expected a gain in [0, 1000] 1/s");
  EXPECT_EQ(message_of([&] { v.positive("period", -1.0, "a period > 0 s"); }),
            "FooOptions.period = -1: expected a period > 0 s");
  EXPECT_EQ(message_of([&] { v.require(false, "count", 0, "an integer >= 1"); }),
            "FooOptions.count = 0: expected an integer >= 1");
  EXPECT_EQ(message_of([&] { v.fail("R", "not a rotation"); }), "FooOptions.R: not a rotation");
  EXPECT_EQ(message_of([&] { v.nested("loss").positive("scale", 0.0, "> 0"); }),
            "FooOptions.loss.scale = 0: expected > 0");
  EXPECT_EQ(v.nested("loss").owner(), "FooOptions.loss");
}

TEST(Validator, ChecksOfDoublesRejectNanAndInfinity) {
  const juggler::Validator v("X");
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  for (const double bad : {nan, inf, -inf}) {
    EXPECT_THROW(v.range("a", bad, -inf, inf, "finite"), std::invalid_argument) << bad;
    EXPECT_THROW(v.finite("a", bad, "finite"), std::invalid_argument) << bad;
    EXPECT_THROW(v.non_negative("a", bad, ">= 0"), std::invalid_argument) << bad;
  }
  EXPECT_THROW(v.positive("a", nan, "> 0"), std::invalid_argument);
  EXPECT_THROW(v.positive("a", inf, "> 0"), std::invalid_argument);
  EXPECT_THROW(v.positive("a", 0.0, "> 0"), std::invalid_argument);
  EXPECT_THROW(v.non_negative("a", -1e-300, ">= 0"), std::invalid_argument);
  // the bounds themselves are allowed
  EXPECT_NO_THROW(v.range("a", 0.0, 0.0, 1.0, "[0, 1]"));
  EXPECT_NO_THROW(v.range("a", 1.0, 0.0, 1.0, "[0, 1]"));
  EXPECT_NO_THROW(v.non_negative("a", 0.0, ">= 0"));
  EXPECT_NO_THROW(v.positive("a", 1e-300, "> 0"));
  EXPECT_NO_THROW(v.finite("a", -1e300, "finite"));
  EXPECT_NO_THROW(v.require(true, "a", 0, "anything"));
}

}  // namespace

// A status enum declared the one way (core/status.h), in a namespace of its own.
namespace core_test {
enum class FooStatus : int { kOk = 0, kSlow = 1, kSlower = 2, kBadInput = -1 };
JUGGLER_STATUS_NAMES(FooStatus,
    JUGGLER_STATUS_ROW(kOk, "ok"),
    JUGGLER_STATUS_ROW(kSlow, "slow"),
    JUGGLER_STATUS_ROW(kSlower, "slower"),
    JUGGLER_STATUS_ROW(kBadInput, "bad input"));
enum class Fate : int { kSeen = 0, kLost = 1 };  // names, not a status
JUGGLER_ENUM_NAMES(Fate, JUGGLER_STATUS_ROW(kSeen, "seen"), JUGGLER_STATUS_ROW(kLost, "lost"));
enum class Plain : int { kA = 0 };  // no names at all
}  // namespace core_test

namespace {

TEST(StatusPattern, TheMacroMarksNamesAndChecks) {
  using core_test::FooStatus;
  static_assert(juggler::is_status_enum_v<FooStatus>);
  static_assert(!juggler::is_status_enum_v<core_test::Fate>);
  static_assert(!juggler::is_status_enum_v<core_test::Plain>);
  static_assert(!juggler::is_status_enum_v<int>);
  static_assert(sizeof(core_test::kFooStatusNames) / sizeof(core_test::kFooStatusNames[0]) == 4);
  EXPECT_STREQ(to_string(FooStatus::kSlow), "slow");  // found by argument-dependent lookup
  EXPECT_STREQ(core_test::to_string(core_test::Fate::kLost), "lost");
  EXPECT_STREQ(core_test::kFooStatusNames[3].id, "kBadInput");
  EXPECT_STREQ(juggler::status_name(core_test::kFooStatusNames, FooStatus::kBadInput), "bad input");
  EXPECT_STREQ(juggler::status_name(core_test::kFooStatusNames, static_cast<FooStatus>(7)), "unknown status");
  // the sign convention, in the module's namespace too (the macro's using-declarations)
  EXPECT_TRUE(core_test::is_ok(FooStatus::kOk));
  EXPECT_TRUE(core_test::usable(FooStatus::kSlower) && core_test::is_degraded(FooStatus::kSlower));
  EXPECT_FALSE(core_test::is_ok(FooStatus::kSlow));
  EXPECT_TRUE(core_test::is_failure(FooStatus::kBadInput) && !core_test::usable(FooStatus::kBadInput));
  EXPECT_FALSE(juggler::is_degraded(FooStatus::kOk) || juggler::is_failure(FooStatus::kOk));
}

TEST(StatusPattern, WellFormedTablesListEveryCodeOnceWithoutAGap) {
  using core_test::FooStatus;
  using Row = juggler::StatusName<FooStatus>;
  constexpr Row good[] = {{FooStatus::kOk, "kOk", ""}, {FooStatus::kBadInput, "kBadInput", ""}};
  constexpr Row twice[] = {{FooStatus::kOk, "kOk", ""}, {FooStatus::kOk, "kOk", ""}};
  constexpr Row gap[] = {{FooStatus::kOk, "kOk", ""}, {FooStatus::kSlower, "kSlower", ""}};
  constexpr Row no_ok[] = {{FooStatus::kSlow, "kSlow", ""}, {FooStatus::kSlower, "kSlower", ""}};
  static_assert(juggler::status_table_well_formed(good));
  static_assert(!juggler::status_table_well_formed(twice));
  static_assert(!juggler::status_table_well_formed(gap));
  static_assert(!juggler::status_table_well_formed(no_ok));
  static_assert(juggler::status_table_well_formed(core_test::kFooStatusNames));
  SUCCEED();
}

}  // namespace
