// Fuzz target: the CSV data-log reader (columns by name, transition or
// per-tick rows, episode and t columns, BOM, CRLF, comments, quotes, skipped
// rows). Any input either parses into finite matrices of the right shape
// with a consistent run structure, or throws std::exception; nothing else
// may happen.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <exception>
#include <string>

#include "datalog.hpp"
#include "input_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const adp::fuzz::InputFile input("datalog", "", data, size);
  const std::string& path = input.path();
  try {
    const adp::cli::DataLog log = adp::cli::read_datalog(path, 2, 1, 1);
    const Eigen::Index T = log.size();
    if (log.n != 2 || log.m != 1 || log.X.rows() != 2 || log.V.rows() != 1 || log.U.rows() != 1 ||
        log.Xnext.rows() != 2 || T < 1 || log.V.cols() != T || log.U.cols() != T || log.Xnext.cols() != T)
      std::abort();
    if (!log.X.allFinite() || !log.V.allFinite() || !log.U.allFinite() || !log.Xnext.allFinite()) std::abort();
    if (static_cast<Eigen::Index>(log.run.size()) != T || static_cast<Eigen::Index>(log.chained.size()) != T)
      std::abort();
    // Runs number from 0 and rise by at most one from transition to transition.
    if (log.run[0] != 0) std::abort();
    for (Eigen::Index k = 1; k < T; ++k) {
      const Eigen::Index d = log.run[static_cast<std::size_t>(k)] - log.run[static_cast<std::size_t>(k - 1)];
      if (d != 0 && d != 1) std::abort();
    }
    if (log.info.runs != log.run.back() + 1) std::abort();
    // A chained transition is followed, in its run, by one starting from its x_next.
    for (Eigen::Index k = 0; k < T; ++k)
      if (log.chained[static_cast<std::size_t>(k)] &&
          (k + 1 == T || log.run[static_cast<std::size_t>(k)] != log.run[static_cast<std::size_t>(k + 1)] ||
           log.Xnext.col(k) != log.X.col(k + 1)))
        std::abort();
    if (log.info.skipped < 0 || log.info.skipped > log.info.rows) std::abort();
  } catch (const std::exception&) {
  }
  return 0;
}
