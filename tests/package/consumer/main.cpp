// The controller in an image of its own: parameters baked into flash from
// the header `adp export` generated, a HAL backend of the application's own
// (here a float model of the paper's Example 1 plant and its dead-zone, so
// the loop can be checked), the tick called once per control period.
//
// Prints the final state and exits 0 if the controller armed, every command
// stayed finite and inside the blob's command limits, and the state moved
// towards the origin; 1 otherwise.
#include <cmath>  // std::isfinite, a compiler builtin (no libm)
#include <cstdint>

#include "adp/controller.hpp"
#include "adp/hal/cortex_m/console.hpp"
#include "params_example1.hpp"

namespace {

namespace baked = adp::baked::example1;
using Shape = baked::ParamsShape;

// Example 1 (x1' = x1 + 0.05 x2, x2' = -0.0005 x1 - 0.0335 x1^3 + x2 + 0.05 u)
// behind the dead-zone u = v -+ 0.1 outside |v| < 0.1.
struct Example1Plant {
  float x[Shape::n] = {1.0f, -1.0f};
  float v_min = 0.0f, v_max = 0.0f;
  bool commands_ok = true;

  std::uint32_t now() noexcept { return ticks_ * 1000u; }
  void read_state(float* out) noexcept {
    for (int i = 0; i < Shape::n; ++i) out[i] = x[i];
  }
  void write_command(const float* v) noexcept {
    commands_ok = commands_ok && std::isfinite(v[0]) && v[0] >= v_min && v[0] <= v_max;
    const float u = v[0] >= 0.1f ? v[0] - 0.1f : (v[0] <= -0.1f ? v[0] + 0.1f : 0.0f);
    const float x1 = x[0], x2 = x[1];
    x[0] = x1 + 0.05f * x2;
    x[1] = -0.0005f * x1 - 0.0335f * x1 * x1 * x1 + x2 + 0.05f * u;
    ++ticks_;
  }
  void record(const adp::Telemetry<Shape::n, Shape::m>&) noexcept {}

 private:
  std::uint32_t ticks_ = 0;
};

Example1Plant g_plant;
adp::Controller<Shape, Example1Plant> g_controller{g_plant};

}  // namespace

int main() {
  adp::hal::cortex_m::Console out;
  const adp::blob::Status s = g_controller.init(baked::kParams, sizeof baked::kParams);
  if (s != adp::blob::Status::Ok) {
    out.put("controller refused its parameters: ").put(adp::blob::status_name(s)).put('\n');
    return 1;
  }
  g_plant.v_min = g_controller.params().command_min[0];
  g_plant.v_max = g_controller.params().command_max[0];
  const auto norm2 = [] { return g_plant.x[0] * g_plant.x[0] + g_plant.x[1] * g_plant.x[1]; };
  const float start = norm2();
  for (int k = 0; k < 200; ++k) g_controller.tick();
  const float end = norm2();
  out.put("consumer: armed ")
      .put(g_controller.armed() ? "yes" : "no")
      .put(", commands within limits ")
      .put(g_plant.commands_ok ? "yes" : "no")
      .put(", |x|^2 ")
      .put_sci(start)
      .put(" -> ")
      .put_sci(end)
      .put('\n');
  return g_controller.armed() && g_plant.commands_ok && end < start ? 0 : 1;
}
