// The checks behind every Params struct's `validate()` (the result types are public, quadform/validation.hpp).
// Used at configuration only, never in a step, so it may allocate.
#pragma once

#include <cmath>
#include <sstream>
#include <string>
#include <type_traits>

#include "quadform/validation.hpp"

namespace quadform {

namespace detail {

/// A number as a message shows it: shortest natural form ("0.15", "0", "-1", "inf"), not std::to_string's.
inline std::string num(double v) {
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  std::ostringstream s;
  s << v;
  return s.str();
}

/// Collects the first failed check. Usage: `Checker c; c.positive("mass", mass); ...; return c.result();`
class Checker {
 public:
  template <typename T>
  Checker& positive(const char* field, T value) {
    return in_range(field, value, 0.0, INFINITY, true, true);
  }
  template <typename T>
  Checker& non_negative(const char* field, T value) {
    return in_range(field, value, 0.0, INFINITY, false, true);
  }
  template <typename T>
  Checker& finite(const char* field, T value) {
    if (!error_ && !std::isfinite(static_cast<double>(value))) {
      fail(field, value, "must be a finite number");
    }
    return *this;
  }
  /// value in (0, inf]: a positive limit or gate that `inf` turns off.
  template <typename T>
  Checker& positive_or_off(const char* field, T value) {
    if (!error_ && !(static_cast<double>(value) > 0.0)) fail(field, value, "is out of range: allowed (0, inf]");
    return *this;
  }
  /// value in (lo, hi) / [lo, hi] as `lo_open` / `hi_open` say; infinite bounds are always open.
  template <typename T>
  Checker& in_range(const char* field, T value, double lo, double hi, bool lo_open, bool hi_open) {
    if (error_) return *this;
    const double v = static_cast<double>(value);
    const bool ok = std::isfinite(v) && (lo_open ? v > lo : v >= lo) && (hi_open ? v < hi : v <= hi);
    if (!ok) {
      std::ostringstream range;
      range << "is out of range: allowed " << (lo_open ? "(" : "[") << bound(lo) << ", " << bound(hi)
            << (hi_open ? ")" : "]");
      fail(field, value, range.str());
    }
    return *this;
  }
  /// Adopts the error of a nested struct's validate(), prefixing its field with `prefix.`.
  Checker& nested(const char* prefix, const Validation& inner) {
    if (!error_ && inner) {
      error_ = ParamError{std::string(prefix) + "." + inner->field, inner->message};
    }
    return *this;
  }
  /// Adopts an error whose field is already a full path.
  Checker& adopt(const Validation& other) {
    if (!error_ && other) error_ = other;
    return *this;
  }
  /// A check that is not a range: `ok` false records `message` for `field`.
  Checker& require(bool ok, const char* field, const std::string& message) {
    if (!error_ && !ok) error_ = ParamError{field, message};
    return *this;
  }
  /// The same with the message built only when the check fails: `message()` returns it. Validation runs for
  /// every vehicle of a formation; formatting the numbers of messages that are never shown cost 60 % of
  /// setting up 10,000 vehicles.
  template <typename Message, typename = std::enable_if_t<std::is_invocable_r_v<std::string, const Message&>>>
  Checker& require(bool ok, const char* field, const Message& message) {
    if (!error_ && !ok) error_ = ParamError{field, message()};
    return *this;
  }
  bool ok() const { return !error_; }
  Validation result() const { return error_; }

 private:
  static std::string bound(double b) {
    if (std::isinf(b)) return b > 0 ? "inf" : "-inf";
    std::ostringstream s;
    s << b;
    return s.str();
  }
  template <typename T>
  void fail(const char* field, T value, const std::string& why) {
    std::ostringstream s;
    s << "= " << static_cast<double>(value) << " " << why;
    error_ = ParamError{field, s.str()};
  }
  Validation error_;
};

}  // namespace detail
}  // namespace quadform
