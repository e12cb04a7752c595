// Fuzz target: the scenario config reader (strict TOML). Any input either
// loads into a consistent Config or throws std::exception.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <string>
#include <unistd.h>

#include "config.hpp"

namespace {
std::string temp_path() {
  // One file per process, in the system's temporary folder.
  static const std::string path =
      (std::filesystem::temp_directory_path() / ("adp_fuzz_config_" + std::to_string(getpid()) + ".toml")).string();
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
    const adp::cli::Config c = adp::cli::load_config(path);
    if (c.n <= 0 || c.m <= 0 || c.Q.rows() != c.n || c.R.rows() != c.m || c.x0.size() != c.n ||
        static_cast<int>(c.dead_zone.size()) != c.m)
      std::abort();
  } catch (const std::exception&) {
  }
  return 0;
}
