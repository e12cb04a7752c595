// Fuzz target: the firmware's blob reader and validator on arbitrary bytes.
// blob::load must never read past the input, never crash, and accept only
// blobs whose every float is finite and whose values pass check_values.
#include <cstddef>
#include <cstdint>
#include <cstdlib>

#include "adp/blob_reader.hpp"
#include "adp/params.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static adp::Params<adp::PaperShape> p;
  const adp::blob::Status s = adp::blob::load(data, size, p);
  if (s == adp::blob::Status::Ok) {
    // An accepted blob is exactly the shape's size and passes the checks again.
    if (size != adp::blob::total_bytes(adp::PaperShape::dims())) std::abort();
    bool finite = true;
    p.for_each_float([&](adp::blob::Section, int, float& v) { finite = finite && adp::detail::is_finite(v); });
    if (!finite || adp::blob::check_values(p) != adp::blob::Status::Ok) std::abort();
  }
  return 0;
}
