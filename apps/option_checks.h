// CLI11 validators for the numeric options of every sub-command (issue 15 item 6).
//
// CLI11's own CLI::PositiveNumber is a Range over doubles: `--threads 0` answered "Value 0 not in
// range 0.000000 to 1797693134862315708...", which names neither what was expected nor that the
// option counts something. These say what they expect in words ("expected a positive integer (1, 2,
// ...), found 0") and reject what a double Range lets through: fractions for counts, nan and inf for
// lengths and times. CLI11 prefixes the message with the option's name (ValidationError).
#pragma once

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <string>

#include <CLI/CLI.hpp>

namespace sphfem::app {

namespace detail {

/// Whether `text` is a whole decimal integer that fits a long; writes it to `value`.
inline bool parse_integer(const std::string& text, long& value)
{
  if (text.empty()) return false;
  char* end = nullptr;
  errno = 0;
  value = std::strtol(text.c_str(), &end, 10);
  return errno == 0 && end == text.c_str() + text.size();
}

/// Whether `text` is a finite decimal number; writes it to `value`.
inline bool parse_finite(const std::string& text, double& value)
{
  if (text.empty()) return false;
  char* end = nullptr;
  value = std::strtod(text.c_str(), &end);
  return end == text.c_str() + text.size() && std::isfinite(value);
}

/// An integer >= `lowest`, described as `what` ("a positive integer (1, 2, ...)").
inline CLI::Validator integer_at_least(long lowest, const std::string& what, const std::string& name)
{
  return CLI::Validator(
      [lowest, what](std::string& text) -> std::string {
        long v = 0;
        if (!parse_integer(text, v) || v < lowest) return "expected " + what + ", found " + text;
        return {};
      },
      name, name);
}

/// A finite number > 0 (`strict`) or >= 0.
inline CLI::Validator finite_number(bool strict, const std::string& what, const std::string& name)
{
  return CLI::Validator(
      [strict, what](std::string& text) -> std::string {
        double v = 0.0;
        if (!parse_finite(text, v) || (strict ? !(v > 0.0) : !(v >= 0.0))) return "expected " + what + ", found " + text;
        return {};
      },
      name, name);
}

}  // namespace detail

/// Counts that cannot be zero: threads, steps per run, repeats.
inline const CLI::Validator positive_integer =
    detail::integer_at_least(1, "a positive integer (1, 2, ...)", "POSITIVE INTEGER");
/// Counts that can: --max-steps 0 sets up and writes the initial state only.
inline const CLI::Validator non_negative_integer =
    detail::integer_at_least(0, "a non-negative integer (0, 1, ...)", "NON-NEGATIVE INTEGER");
/// Lengths [m]: node spacings.
inline const CLI::Validator positive_length = detail::finite_number(true, "a finite length > 0 [m]", "LENGTH > 0");
/// Times [s]: compare and converge times.
inline const CLI::Validator non_negative_time =
    detail::finite_number(false, "a finite time >= 0 [s]", "TIME >= 0");

}  // namespace sphfem::app
