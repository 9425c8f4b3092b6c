#pragma once
// Runtime checks that throw with the condition, the place and a message. Use `assert` for
// internal invariants only; use WCS_CHECK for conditions that depend on input.

#include <sstream>
#include <stdexcept>
#include <string>

namespace wcs {

/// Thrown when a user-supplied value (scenario, flag, file) breaks a documented constraint.
/// The message is meant for the user: it names the field and what was expected.
class InputError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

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
