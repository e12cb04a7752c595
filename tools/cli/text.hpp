// User text echoed in messages: one line a person can read, whatever bytes
// it holds.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

namespace adp::cli {

// s as one readable line: a UTF-8 byte-order mark as "<BOM>", a tab as
// "\t", other control characters and bytes that are not valid UTF-8 as
// "\xNN", and at most max_chars characters (then "...").
std::string printable(std::string_view s, std::size_t max_chars = 120);

}  // namespace adp::cli
