#include "text.hpp"

#include <cstdio>

namespace adp::cli {

namespace {

// Length of the valid UTF-8 sequence at s[i] (0 if there is none).
std::size_t utf8_length(std::string_view s, std::size_t i) {
  const auto b = static_cast<unsigned char>(s[i]);
  std::size_t len = 0;
  unsigned min = 0;
  if (b >= 0xC2 && b <= 0xDF) len = 2, min = 0x80;
  else if (b >= 0xE0 && b <= 0xEF) len = 3, min = 0x800;
  else if (b >= 0xF0 && b <= 0xF4) len = 4, min = 0x10000;
  else return 0;
  if (i + len > s.size()) return 0;
  unsigned cp = b & (0x3F >> (len - 1));
  for (std::size_t k = 1; k < len; ++k) {
    const auto c = static_cast<unsigned char>(s[i + k]);
    if ((c & 0xC0) != 0x80) return 0;
    cp = (cp << 6) | (c & 0x3F);
  }
  if (cp < min || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)) return 0;
  return len;
}

}  // namespace

std::string printable(std::string_view s, std::size_t max_chars) {
  std::string out;
  std::size_t chars = 0;
  for (std::size_t i = 0; i < s.size();) {
    if (chars == max_chars) return out + "...";
    const auto b = static_cast<unsigned char>(s[i]);
    ++chars;
    if (s.substr(i, 3) == "\xEF\xBB\xBF") {
      out += "<BOM>";
      i += 3;
    } else if (b == '\t') {
      out += "\\t";
      ++i;
    } else if (b >= 0x20 && b < 0x7F) {
      out += static_cast<char>(b);
      ++i;
    } else if (const std::size_t len = b >= 0x80 ? utf8_length(s, i) : 0;
               len > 0 && !(b == 0xC2 && static_cast<unsigned char>(s[i + 1]) < 0xA0)) {  // C1 controls are escaped
      out.append(s.substr(i, len));
      i += len;
    } else {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02X", b);
      out += buf;
      ++i;
    }
  }
  return out;
}

}  // namespace adp::cli
