// The readers under fuzz take a path: each input is written to one file per
// process in the system's temporary folder, overwritten by the next input.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <unistd.h>

namespace adp::fuzz {

// Writes data to adp_fuzz_<name>_<pid><suffix> and returns its path; aborts
// if the file cannot be written (a broken harness, not a finding).
inline std::string write_input(const char* name, const char* suffix, const std::uint8_t* data, std::size_t size) {
  const std::string file = "adp_fuzz_" + std::string(name) + "_" + std::to_string(getpid()) + suffix;
  const std::string path = (std::filesystem::temp_directory_path() / file).string();
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr) std::abort();
  if (size > 0 && std::fwrite(data, 1, size, f) != size) std::abort();
  std::fclose(f);
  return path;
}

}  // namespace adp::fuzz
