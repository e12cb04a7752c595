// Fuzz target: the CSV data-log reader (x1,x2,v,u,x1_next,x2_next). Any
// input either parses into finite matrices of the right shape or throws
// std::exception; nothing else may happen.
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
    if (log.n != 2 || log.m != 1 || log.X.rows() != 2 || log.V.rows() != 1 || log.U.rows() != 1 ||
        log.Xnext.rows() != 2 || log.size() < 1)
      std::abort();
    if (!log.X.allFinite() || !log.V.allFinite() || !log.U.allFinite() || !log.Xnext.allFinite()) std::abort();
  } catch (const std::exception&) {
  }
  return 0;
}
