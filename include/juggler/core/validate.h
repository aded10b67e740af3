#pragma once
// The one way setup code validates its options and parameters: every check throws
// std::invalid_argument with the message
//
//   "<Owner>.<field> = <value>: expected <what is allowed>"
//
// so the user reads which struct, which field, the value given and the range.
//
//   void FooOptions::validate() const {
//     const Validator v("FooOptions");
//     v.range("gain", gain, 0.0, 1e3, "a gain in [0, 1000] 1/s");
//     v.positive("period", period, "a period > 0 s");
//     v.require(count >= 1, "count", count, "an integer >= 1");
//   }
//
// Checks of doubles also reject NaN and infinities (a range check is a finiteness check).
//
// Options that a real-time call re-checks on every call (Dopri5Options, ImpactOptions)
// also offer `const char* check() const noexcept`: nullptr when valid, else the same
// "<Owner>.<field>: expected ..." message without the value (no formatting, no
// allocation); the call then returns its kInvalidOptions status, and validate() throws
// that message at setup.
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

namespace juggler {

class Validator {
 public:
  explicit Validator(std::string owner) : owner_(std::move(owner)) {}

  /// Throws unless ok.
  template <typename T>
  void require(bool ok, const char* field, const T& value, const char* expected) const {
    if (!ok) fail(field, value, expected);
  }
  /// A finite value.
  void finite(const char* field, double value, const char* expected) const {
    require(std::isfinite(value), field, value, expected);
  }
  /// A finite value in [lo, hi].
  void range(const char* field, double value, double lo, double hi, const char* expected) const {
    require(std::isfinite(value) && value >= lo && value <= hi, field, value, expected);
  }
  /// A finite value > 0.
  void positive(const char* field, double value, const char* expected) const {
    require(std::isfinite(value) && value > 0.0, field, value, expected);
  }
  /// A finite value >= 0.
  void non_negative(const char* field, double value, const char* expected) const {
    require(std::isfinite(value) && value >= 0.0, field, value, expected);
  }

  /// Throws "<Owner>.<field> = <value>: expected <expected>".
  template <typename T>
  [[noreturn]] void fail(const char* field, const T& value, const char* expected) const {
    std::ostringstream os;
    os << owner_ << "." << field << " = " << value << ": expected " << expected;
    throw std::invalid_argument(os.str());
  }
  /// Throws "<Owner>.<field>: <what>" (for values that do not print, like a matrix).
  [[noreturn]] void fail(const char* field, const std::string& what) const {
    throw std::invalid_argument(owner_ + "." + field + ": " + what);
  }
  /// A validator for a nested struct: "<Owner>.<member>".
  Validator nested(const std::string& member) const { return Validator(owner_ + "." + member); }
  const std::string& owner() const { return owner_; }

 private:
  std::string owner_;
};

}  // namespace juggler
