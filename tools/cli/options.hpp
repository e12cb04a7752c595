// Checks on the CLI's numeric options, with messages of normal size.
#pragma once

#include <CLI/CLI.hpp>

namespace adp::cli {

// An integer option in [lo, hi]. The text must be a whole number in range:
// nothing is rounded or saturated (CLI11 alone reads 99999999999999999999
// as 2^63 - 1), and the message names the value and the bounds as numbers
// (CLI11's NonNegativeNumber printed its bound, DBL_MAX, in 309 digits).
CLI::Validator integer_in(long long lo, long long hi);

// A number option in [lo, hi]: finite, and in range as written (CLI::Range
// lets a NaN through, since it compares false both ways, and a --timeout nan
// then waited for ever).
CLI::Validator number_in(double lo, double hi);

}  // namespace adp::cli
