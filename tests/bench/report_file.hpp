// Benchmark reports are written whole or not at all: to path + ".tmp", then
// renamed over path, so a reader never sees a partial report.
#pragma once

#include <cstdio>
#include <fstream>
#include <string>

namespace adp::bench {

// Returns false (and leaves path as it was) when the report cannot be written.
inline bool write_report(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream f(tmp);
    if (!(f << text) || !(f.flush())) {
      std::remove(tmp.c_str());
      return false;
    }
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    return false;
  }
  return true;
}

}  // namespace adp::bench
