// The minimal real-time application image whose size is the application's
// footprint budget (app_flash_bytes, app_ram_bytes, app_isr_stack_bytes,
// app_main_stack_bytes in budgets.json): startup, the MPS2 board (clock,
// tick timer, UART, watchdog, emulated parameter flash), the Application
// (controller, staging parameters, rings, link, slot store, update
// receiver) and its vectors; the sensor and actuator are two memory words.
// No world, no semihosting but the exit. It boots from its flash (empty at
// power-on: disarmed, the boot period), runs 50 ticks of the main loop and
// exits 0 if the application ticked, so the image is checked to work.
#include <cstdint>

#include "adp/app/application.hpp"
#include "adp/app/mps2/board.hpp"
#include "adp/app/mps2/vectors.hpp"

namespace {

using Shape = adp::PaperShape;
constexpr int n = Shape::n, m = Shape::m;

struct Io {
  volatile float x[n] = {};
  volatile float v[m] = {};
  void read_state(float* out) noexcept {
    for (int i = 0; i < n; ++i) out[i] = x[i];
  }
  void write_command(const float* cmd) noexcept {
    for (int j = 0; j < m; ++j) v[j] = cmd[j];
  }
};

Io g_io;
using Board = adp::app::mps2::Board<Io>;
Board g_board{g_io};
adp::app::Application<Shape, Board> g_app{g_board};

}  // namespace

ADP_MPS2_APPLICATION_VECTORS(g_app)

int main() {
  g_board.init();
  g_board.set_wake_companion(true);  // under QEMU (adp/app/mps2/board.hpp)
  g_app.boot();
  while (g_app.ticks() < 50u) g_app.step();
  return g_app.ticks() >= 50u ? 0 : 1;
}
