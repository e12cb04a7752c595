// The readers under fuzz take a path: each input is written to a file in the
// system's temporary folder (one name per process) for the call, then removed.
#pragma once

#include <unistd.h>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

namespace adp::fuzz {

// Writes data to adp_fuzz_<name>_<pid><suffix> and removes it again when
// it goes out of scope, so that a fuzz run leaves no file behind; aborts if
// the file cannot be written (a broken harness, not a finding).
class InputFile {
 public:
  InputFile(const char* name, const char* suffix, const std::uint8_t* data, std::size_t size)
      : path_((std::filesystem::temp_directory_path() /
               ("adp_fuzz_" + std::string(name) + "_" + std::to_string(getpid()) + suffix))
                  .string()) {
    std::FILE* f = std::fopen(path_.c_str(), "wb");
    if (f == nullptr) std::abort();
    if (size > 0 && std::fwrite(data, 1, size, f) != size) std::abort();
    std::fclose(f);
  }
  ~InputFile() { std::remove(path_.c_str()); }
  InputFile(const InputFile&) = delete;
  InputFile& operator=(const InputFile&) = delete;
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

}  // namespace adp::fuzz
