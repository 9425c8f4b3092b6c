#pragma once
// Runtime checks that throw with the condition, the place and a message. Use `assert` for
// internal invariants only; use WCS_CHECK for conditions that depend on input.

#include <charconv>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

namespace wcs {

/// Thrown when a user-supplied value (scenario, flag, file) breaks a documented constraint.
/// The message is meant for the user: it names the field and what was expected.
///
/// A structured error also carries the key path of the value at fault in the typed spec that
/// checked it ("power_budget", "plants[2].controller.R", "plants[2]" for the plant as a whole),
/// so that a file reader can put the file and line in front without searching the message:
/// what() is "KEY.PATH: DETAIL", key_path() and detail() the two parts.
class InputError : public std::invalid_argument {
 public:
  explicit InputError(const std::string& message) : std::invalid_argument(message), detail_(message) {}
  InputError(const std::string& key_path, const std::string& detail)
      : std::invalid_argument(key_path.empty() ? detail : key_path + ": " + detail),
        key_path_(key_path),
        detail_(detail) {}

  /// Empty for an unstructured error.
  const std::string& key_path() const { return key_path_; }
  /// The message without the key path.
  const std::string& detail() const { return detail_; }

  /// The same error one level down: under "plants[2]" the key path "cost" becomes
  /// "plants[2].cost" (an unstructured error gets the prefix as its key path).
  InputError Under(const std::string& prefix) const {
    return InputError(key_path_.empty() ? prefix : key_path_[0] == '[' ? prefix + key_path_ : prefix + "." + key_path_,
                      detail_);
  }

 private:
  std::string key_path_;
  std::string detail_;
};

/// A double in its shortest form that reads back exactly ("-3", "0.4", "1e-06"), for messages.
inline std::string ShortestNumber(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

/// Thrown when a computation fails for numerical reasons (solver failure, non-finite values).
class NumericalError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

namespace detail {
[[noreturn]] inline void ThrowCheck(const char* cond, const char* file, int line,
                                    const std::string& msg) {
  std::ostringstream os;
  os << msg << " (check '" << cond << "' failed at " << file << ":" << line << ")";
  throw std::logic_error(os.str());
}
}  // namespace detail

}  // namespace wcs

/// WCS_REQUIRE_AT("plants[2].cost", ok, "expected ..., got " << v): throws a structured
/// wcs::InputError whose key path is the first argument.
#define WCS_REQUIRE_AT(key_path, cond, msg)                               \
  do {                                                                    \
    if (!(cond)) {                                                        \
      std::ostringstream wcs_require_os_;                                 \
      wcs_require_os_ << msg;                                             \
      throw ::wcs::InputError((key_path), wcs_require_os_.str());          \
    }                                                                     \
  } while (false)

/// WCS_CHECK(cond, "expected 3 columns, got " << n): throws std::logic_error when cond is false.
#define WCS_CHECK(cond, msg)                                              \
  do {                                                                    \
    if (!(cond)) {                                                        \
      std::ostringstream wcs_check_os_;                                   \
      wcs_check_os_ << msg;                                               \
      ::wcs::detail::ThrowCheck(#cond, __FILE__, __LINE__, wcs_check_os_.str()); \
    }                                                                     \
  } while (false)

/// WCS_REQUIRE(cond, "p_max must be > 0, got " << p): throws wcs::InputError with the message.
#define WCS_REQUIRE(cond, msg)                                            \
  do {                                                                    \
    if (!(cond)) {                                                        \
      std::ostringstream wcs_require_os_;                                 \
      wcs_require_os_ << msg;                                             \
      throw ::wcs::InputError(wcs_require_os_.str());                     \
    }                                                                     \
  } while (false)
