// Compiles the controller templates for the paper's shapes (float and
// fixed-point network backends, and the adaptive inverse) under the
// firmware's strict flags (no exceptions, RTTI or double promotion), so a
// violation anywhere on the tick path fails the firmware build itself, on the
// host and on every target. It includes the umbrella header, so every
// firmware header compiles there too.
#include "adp/adp.hpp"

namespace adp {
namespace detail {
struct NullBackend {
  std::uint32_t now() noexcept { return 0; }
  void read_state(float* x) noexcept { x[0] = x[1] = 0.0f; }
  void write_command(const float*) noexcept {}
  void record(const Telemetry<2, 1>&) noexcept {}
};
}  // namespace detail
template class Controller<PaperShape, detail::NullBackend>;
template class Controller<PaperShape, detail::NullBackend, FixedNetworks>;
template class Controller<PaperShape, detail::NullBackend, FloatNetworks, DeadZoneAdaptation>;
template class Controller<PaperShape, detail::NullBackend, FixedNetworks, DeadZoneAdaptation>;
}  // namespace adp
