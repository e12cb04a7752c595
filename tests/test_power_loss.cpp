// labels: unit
// The power-loss campaign of a parameter update, as MCUboot's simulator
// runs it: count the flash operations of one update (B over a running A),
// then for every operation and several tears of it (nothing done, parts
// done with a partly changed word, all done) cut the power there, power up,
// reboot, and check that the application arms with A or with B, never a
// mix, never disarmed; B exactly when the commit word was written whole.
// Every path is the firmware's own: the link frames, the update receiver,
// the slot store, the emulated NOR and the boot, on the host model of the
// flash (the MPS2 layout).
//
// Writes $ADP_BUILD_DIR/reports/power_loss.json (cut_points, armed_old,
// armed_new, armed_mixed, disarmed), keeping the target_* figures the QEMU
// sample (tests/target/app_scenarios.py power_cut) adds to the same file.
#include <catch2/catch.hpp>

#include <nlohmann/json.hpp>

#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <vector>

#include "adp/app/slot_store.hpp"
#include "adp/sim/nor_flash.hpp"
#include "support/app_host.hpp"
#include "support/reference_params.hpp"

namespace {

using adp::PaperShape;
using Host = adp::test::AppHost<PaperShape>;
using Device = adp::sim::NorFlashModel::Device;
using Bytes = std::vector<std::uint8_t>;

Bytes blob(std::uint32_t seed) {
  return adp::test::reference_blob(
      adp::test::reference_params<PaperShape>(adp::sim::DeadZone::paper_linear(), -2.1, 2.1, seed));
}

Bytes running(const Host& h) {
  const auto& p = h.app->controller().params();
  Bytes b(sizeof p);
  std::memcpy(b.data(), &p, sizeof p);
  return b;
}

}  // namespace

TEST_CASE("a power cut at any flash operation of an update boots the old or the new parameters, never a mix") {
  const Bytes a = blob(7), b = blob(8);
  adp::sim::NorFlashModel flash;
  Bytes with_a, params_a, params_b;
  std::uint32_t operations = 0;
  {
    Host h(flash);
    h.boot();
    REQUIRE(h.update(a).result == 0u);
    params_a = running(h);
    with_a = flash.memory();
    flash.device().arm_cut(Device::kNoCut, 0);  // count from here
    REQUIRE(h.update(b).result == 0u);
    operations = flash.device().operations();
    params_b = running(h);
  }
  REQUIRE(params_a != params_b);
  // Erase every sector of the slot, one program per chunk, the header, the commit word.
  CHECK(operations == 4u + (b.size() + 127u) / 128u + 2u);

  const std::uint32_t tears[] = {Device::kTearNone, 1u, 3u, 17u, 1000u, Device::kTearComplete};
  long cut_points = 0, old_ = 0, new_ = 0, mixed = 0, disarmed = 0, committed = 0;
  for (std::uint32_t op = 0; op < operations; ++op) {
    for (std::uint32_t tear : tears) {
      flash.memory() = with_a;
      flash.power_on();
      Host h(flash);
      h.boot();
      REQUIRE(running(h) == params_a);
      flash.device().arm_cut(op, tear);
      h.update(b);
      REQUIRE_FALSE(flash.powered());  // the cut happened
      // Power returns; the part boots from what the flash holds.
      flash.power_on();
      flash.device().disarm_cut();
      h.reboot();
      ++cut_points;
      // Was B's commit word written whole? Then B must boot.
      const adp::app::SlotStore<Device> store(flash.device());
      const bool b_committed = store.inspect(1).state == adp::app::SlotState::Valid;
      committed += b_committed;
      const bool armed = h.app->controller().armed();
      const Bytes p = armed ? running(h) : Bytes{};
      if (!armed) ++disarmed;
      else if (p == params_a) ++old_;
      else if (p == params_b) ++new_;
      else ++mixed;
      INFO("cut at operation " << op << " of " << operations << ", tear " << tear);
      CHECK(armed);
      CHECK((p == (b_committed ? params_b : params_a)));
      CHECK_FALSE(h.app->selection().fell_back);  // an interrupted update is not a corruption
    }
  }
  std::printf(
      "power-loss campaign: %ld cut points over %u flash operations of one update: %ld armed old, %ld armed "
      "new, %ld mixed, %ld disarmed\n",
      cut_points, operations, old_, new_, mixed, disarmed);
  CHECK(mixed == 0);
  CHECK(disarmed == 0);
  CHECK(old_ + new_ == cut_points);
  CHECK(new_ == committed);
  CHECK(new_ >= 1);  // the commit word's own completed cut

  const char* build = std::getenv("ADP_BUILD_DIR");
  REQUIRE(build != nullptr);
  const std::filesystem::path path = std::filesystem::path(build) / "reports" / "power_loss.json";
  nlohmann::json report = nlohmann::json::object();
  if (std::filesystem::exists(path)) {
    std::ifstream in(path);
    const nlohmann::json old = nlohmann::json::parse(in, nullptr, false);
    if (old.is_object())
      for (const auto& [k, v] : old.items())
        if (k.rfind("target_", 0) == 0) report[k] = v;
  }
  report["cut_points"] = cut_points;
  report["armed_old"] = old_;
  report["armed_new"] = new_;
  report["armed_mixed"] = mixed;
  report["disarmed"] = disarmed;
  report["update_operations"] = operations;
  report["tears_per_operation"] = std::size(tears);
  report["method"] =
      "host model of the emulated NOR (hal/include/adp/hal/emulated_nor.hpp, the MPS2 layout); blob B sent over "
      "the link to an application running A; each flash operation cut with each tear, then power on and reboot "
      "(tests/test_power_loss.cpp); target_*: a sample cut by the guest on QEMU (tests/target/app_scenarios.py)";
  std::filesystem::create_directories(path.parent_path());
  {
    std::ofstream out(path.string() + ".tmp");
    out << report.dump(2) << "\n";
  }
  std::filesystem::rename(path.string() + ".tmp", path);
}
