// A number in a message: `digits` significant digits in the shortest of
// plain and exponent notation (printf's %g), so a huge bound reads 1.8e+308
// rather than 309 digits; inf and nan as such. exact_text is the shortest
// text that reads back as the same double, for a value the user wrote that
// is compared against a bound (4.0000001 must not read 4). channel_columns
// names an input channel in a message.
#pragma once

#include <algorithm>
#include <charconv>
#include <cstdio>
#include <string>

namespace adp {

inline std::string number_text(double x, int digits = 6) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.*g", std::clamp(digits, 1, 17), x);
  return buf;
}

inline std::string exact_text(double x) {
  char buf[40];
  const auto r = std::to_chars(buf, buf + sizeof buf, x);
  return std::string(buf, r.ptr);
}

// "channel 0 (v1, u1)": an input channel by its index from 0, as the
// config's arrays count, and by the data log's columns, numbered from 1.
inline std::string channel_columns(int channel) {
  const std::string c = std::to_string(channel + 1);
  return "channel " + std::to_string(channel) + " (v" + c + ", u" + c + ")";
}

}  // namespace adp
