#include "options.hpp"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <string>

#include "adp/format.hpp"

namespace adp::cli {

namespace {

// The option's text as typed, shortened if long.
std::string shown(const std::string& text) {
  constexpr std::size_t kMax = 32;
  return "'" + (text.size() <= kMax ? text : text.substr(0, kMax) + "...") + "'";
}

}  // namespace

CLI::Validator integer_in(long long lo, long long hi) {
  const std::string range = "[" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
  return CLI::Validator(
      [lo, hi, range](std::string& text) -> std::string {
        char* end = nullptr;
        errno = 0;
        const long long v = std::strtoll(text.c_str(), &end, 10);
        const bool whole = !text.empty() && end == text.c_str() + text.size();
        const bool overflow = errno == ERANGE;
        if (whole && !overflow && v >= lo && v <= hi) return {};
        // Read as a number to say what it is.
        const double d = std::strtod(text.c_str(), &end);
        const bool number = !text.empty() && end == text.c_str() + text.size() && std::isfinite(d);
        if (!number) return shown(text) + " is not a whole number";
        if (!whole && d != std::floor(d)) return number_text(d) + " is not a whole number";
        // 1e3, 0x10: a whole number, but not in decimal digits.
        if (!whole && std::abs(d) < 1e18)
          return shown(text) + " is not written in decimal digits (write " + number_text(d) + ")";
        return (whole && !overflow ? std::to_string(v) : shown(text)) + " is outside " + range;
      },
      "in " + range, "INTEGER_IN");
}

CLI::Validator number_in(double lo, double hi) {
  const std::string range = "[" + number_text(lo) + ", " + number_text(hi) + "]";
  return CLI::Validator(
      [lo, hi, range](std::string& text) -> std::string {
        char* end = nullptr;
        const double d = std::strtod(text.c_str(), &end);
        const bool number = !text.empty() && end == text.c_str() + text.size();
        if (!number || !std::isfinite(d)) return shown(text) + " is not a finite number";
        if (d >= lo && d <= hi) return {};
        return shown(text) + " is outside " + range;
      },
      "in " + range, "NUMBER_IN");
}

}  // namespace adp::cli
