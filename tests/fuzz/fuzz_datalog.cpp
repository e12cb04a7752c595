// Fuzz target: the CSV data-log reader (x1,x2,v,u,x1_next,x2_next). Any
// input either parses into finite matrices of the right shape or throws
// std::exception; nothing else may happen.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <string>
#include <unistd.h>

#include "datalog.hpp"

namespace {
std::string temp_path() {
  // One file per process, in the system's temporary folder.
  static const std::string path =
      (std::filesystem::temp_directory_path() / ("adp_fuzz_datalog_" + std::to_string(getpid()) + "")).string();
  return path;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = temp_path();
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr) std::abort();
  if (size > 0 && std::fwrite(data, 1, size, f) != size) std::abort();
  std::fclose(f);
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
