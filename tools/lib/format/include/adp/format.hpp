// A number in a message: `digits` significant digits in the shortest of
// plain and exponent notation (printf's %g), so a huge bound reads 1.8e+308
// rather than 309 digits; inf and nan as such.
#pragma once

#include <algorithm>
#include <cstdio>
#include <string>

namespace adp {

inline std::string number_text(double x, int digits = 6) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.*g", std::clamp(digits, 1, 17), x);
  return buf;
}

}  // namespace adp
