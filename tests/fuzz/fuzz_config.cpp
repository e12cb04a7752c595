// Fuzz target: the scenario config reader (strict TOML). Any input either
// loads into a consistent Config or throws std::exception.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <exception>
#include <string>

#include "config.hpp"
#include "input_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const adp::fuzz::InputFile input("config", ".toml", data, size);
  const std::string& path = input.path();
  try {
    const adp::cli::Config c = adp::cli::load_config(path);
    if (c.n <= 0 || c.m <= 0 || c.Q.rows() != c.n || c.R.rows() != c.m || c.x0.size() != c.n ||
        static_cast<int>(c.dead_zone.size()) != c.m)
      std::abort();
  } catch (const std::exception&) {
  }
  return 0;
}
