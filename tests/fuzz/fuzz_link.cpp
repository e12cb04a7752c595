// Fuzz target: the real-time application's serial link (the frame decoder,
// the link commands, the update receiver, the slot store) on arbitrary
// bytes, arriving in pieces between ticks of an application that runs blob
// A (tests/support/app_host.hpp, the host NOR model). Whatever arrives:
// nothing crashes, the controller stays armed, every command is finite and
// inside its limits, no tick misses its deadline, and the parameters that
// run are A's or exactly those of the slot the store now boots (a complete
// update, checked whole, is the only way to change them).
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "adp/blob_reader.hpp"
#include "adp/sim/plant.hpp"
#include "support/app_host.hpp"
#include "support/reference_params.hpp"

namespace {

using adp::PaperShape;
using Host = adp::test::AppHost<PaperShape>;

struct Provisioned {
  adp::sim::NorFlashModel flash;
  std::vector<std::uint8_t> memory;
  adp::Params<PaperShape> a;
  Provisioned() {
    a = adp::test::reference_params<PaperShape>(adp::sim::DeadZone::paper_linear(), -2.1, 2.1, 7u);
    Host h(flash);
    h.boot();
    if (h.update(adp::test::reference_blob(a)).result != 0u) std::abort();
    memory = flash.memory();
  }
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static Provisioned base;
  base.flash.memory() = base.memory;
  base.flash.power_on();
  Host h(base.flash);
  h.boot();
  h.board.state[0] = 0.3f;
  h.board.state[1] = -0.2f;
  // The first byte sets how many bytes arrive between two ticks.
  const std::size_t piece = size == 0 ? 1 : 1 + data[0] % 97;
  for (std::size_t at = size == 0 ? 0 : 1; at < size; at += piece) {
    const std::size_t n = at + piece < size ? piece : size - at;
    h.receive(std::vector<std::uint8_t>(data + at, data + at + n));
    h.tick();
    const auto& p = h.app->controller().params();
    const float v = h.board.command[0];
    if (!h.app->controller().armed() || !(v >= p.command_min[0] && v <= p.command_max[0])) std::abort();
  }
  for (int k = 0; k < 3; ++k) h.tick();
  if (h.app->status().deadline_misses != 0u) std::abort();
  const auto& running = h.app->controller().params();
  if (std::memcmp(&running, &base.a, sizeof running) != 0) {
    // Changed: only to what the store now boots, checked whole.
    const int slot = h.app->store().select().order[0];
    if (slot < 0) std::abort();
    const adp::hal::ParamView v = h.app->store().payload(static_cast<std::size_t>(slot));
    static adp::Params<PaperShape> booted;
    if (adp::blob::load(v.data, v.size, booted) != adp::blob::Status::Ok) std::abort();
    if (std::memcmp(&running, &booted, sizeof running) != 0) std::abort();
  }
  return 0;
}
