// Fuzz target: the JSON artifact reader (tools/cli/json_in.hpp and
// artifacts.cpp), on identified.json and trained.json for the paper's
// 2-state, 1-input plant. Any input either decodes into networks and tables
// whose sizes match the plant, which can then be evaluated, or throws
// std::exception; nothing else may happen (no crash, no read out of bounds,
// no allocation the input's sizes ask for beyond the reader's limits).
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <exception>
#include <string>

#include "artifacts.hpp"
#include "config.hpp"
#include "input_file.hpp"
#include "json_in.hpp"

namespace {

const adp::cli::Config& plant() {
  static const adp::cli::Config c = [] {
    adp::cli::Config k;
    k.name = "fuzz";
    k.n = 2;
    k.m = 1;
    k.x0 = Eigen::Vector2d(1.0, -1.0);
    return k;
  }();
  return c;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const adp::fuzz::InputFile input("artifacts", ".json", data, size);
  adp::cli::json j;
  try {
    j = adp::cli::read_json_file(input.path(), 1 << 20, "artifact");
  } catch (const std::exception&) {
    return 0;
  }
  const adp::cli::Config& c = plant();
  try {
    const adp::cli::IdentifyResult id = adp::cli::identified_from_json(adp::cli::JsonIn(j, "identified.json"), c);
    const auto& ident = id.identification;
    if (ident.dead_zone.size() != 1 || ident.model.net.n() != 2 || ident.model.net.m() != 1 ||
        id.max_increment.size() != 2 || ident.dead_zone[0].table.points() < 2 ||
        ident.dead_zone[0].table.v_neg.size() != ident.dead_zone[0].table.v_pos.size() ||
        ident.dead_zone[0].table.w_pos.size() != ident.dead_zone[0].table.v_pos.size() ||
        ident.dead_zone[0].table.w_neg.size() != ident.dead_zone[0].table.v_pos.size())
      std::abort();
    const auto p = adp::cli::hdp_problem(ident);
    Eigen::MatrixXd dfdu;
    for (double v : {-3.0, -0.05, 0.0, 0.05, 3.0}) {
      (void)p.model(Eigen::Vector2d(v, -v), Eigen::VectorXd::Constant(1, v), &dfdu);
      (void)p.dead_zone[0](v);
      (void)p.inverse[0](v);
    }
  } catch (const std::exception&) {
  }
  try {
    const adp::hdp::Result r = adp::cli::hdp_from_json(adp::cli::JsonIn(j, "trained.json"), c);
    if (r.critic.in() != 2 || r.critic.out() != 1 || r.action.in() != 2 || r.action.out() != 1 ||
        r.action_out_scale.size() != 1 || r.history.empty())
      std::abort();
    adp::hdp::Options o;
    o.state_offset = Eigen::Vector2d::Zero();
    o.state_scale = Eigen::Vector2d::Ones();
    (void)r.value(c.x0, o);
    (void)r.policy(c.x0, o);
  } catch (const std::exception&) {
  }
  return 0;
}
