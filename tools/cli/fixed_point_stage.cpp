// The fixed-point report of `adp run`: how the FixedNetworks backend
// represents an exported blob.
#include "pipeline.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <stdexcept>
#include <tuple>
#include <utility>

#include "adp/blob_reader.hpp"
#include "adp/fixed_networks.hpp"
#include "adp/sim/sil.hpp"
#include "blob_io.hpp"
#include "fixed_point.hpp"
#include "shapes.hpp"

namespace adp::cli {

using Eigen::MatrixXd;
using Eigen::VectorXd;

json fixed_point_report(const Config& c, const std::vector<std::uint8_t>& bytes, const SilRun* float_sil, int probes) {
  json out;
  const blobio::Decoded dec = blobio::read(bytes);
  with_build(dec, [&](auto shape, auto adapt) {
    using S = decltype(shape);
    using A = decltype(adapt);
    constexpr int n = S::n, m = S::m;
    auto p = std::make_unique<Params<S>>();
    if (blob::load(bytes.data(), bytes.size(), *p) != blob::Status::Ok)
      throw std::runtime_error("fixed point: the blob does not load");
    // As the controller loads them (with the model's input gain when the
    // blob asks for the adaptive controller).
    auto nets = std::make_unique<typename FixedNetworks::template For<S, A::active>>();
    const blob::Status status = nets->load(*p);
    out["status"] = blob::status_name(status);
    out["probes"] = probes;
    if (status != blob::Status::Ok) return;
    // The inputs each network can see in the tick: the sanitised state
    // (inside the envelope, or 0) and the predicted output (inside the
    // table's range, or 0), through each network's input map.
    auto range = [](float a, float b, float z) { return std::pair{std::min({a, b, z}), std::max({a, b, z})}; };
    float alo[n], ahi[n], mlo[n + m], mhi[n + m];
    for (int i = 0; i < n; ++i) {
      auto map_a = [&](float x) { return (x - p->state_offset[i]) * p->state_scale[i]; };
      auto map_m = [&](float x) { return (x - p->model_in_offset[i]) * p->model_in_scale[i]; };
      std::tie(alo[i], ahi[i]) = range(map_a(p->envelope_min[i]), map_a(p->envelope_max[i]), map_a(0.0f));
      std::tie(mlo[i], mhi[i]) = range(map_m(p->envelope_min[i]), map_m(p->envelope_max[i]), map_m(0.0f));
    }
    for (int j = 0; j < m; ++j) {
      auto map_u = [&](float u) { return (u - p->model_in_offset[n + j]) * p->model_in_scale[n + j]; };
      std::tie(mlo[n + j], mhi[n + j]) = range(map_u(p->table[j].u_min), map_u(p->table[j].u_max), map_u(0.0f));
    }
    const auto action = fixed_point_errors(p->action, nets->action_network(), alo, ahi, probes, 20261212u);
    const auto model = fixed_point_errors(p->model, nets->model_network(), mlo, mhi, probes, 20261213u);
    double action_max = 0.0, action_output = 0.0, model_max = 0.0, model_share = 0.0;
    for (int j = 0; j < m; ++j) {
      action_max = std::max(action_max, action[static_cast<std::size_t>(j)]);
      action_output = std::max(action_output, action[static_cast<std::size_t>(j)] *
                                                  std::fabs(static_cast<double>(p->action_out_scale[j])));
    }
    for (int i = 0; i < n; ++i) {
      model_max = std::max(model_max, model[static_cast<std::size_t>(i)]);
      model_share = std::max(model_share, model[static_cast<std::size_t>(i)] *
                                              std::fabs(static_cast<double>(p->model_out_scale[i])) /
                                              static_cast<double>(p->residual_limit[i]));
    }
    out["action_max_error"] = action_max;
    out["action_max_error_output_units"] = action_output;
    out["model_max_error"] = model_max;
    out["model_max_error_share_of_residual_limit"] = model_share;
    // The closed loop from x0 with the fixed backend, against the float run
    // (the same controller otherwise: adaptive if the blob asks for it).
    if (float_sil == nullptr) return;
    const SilRun& float_run = *float_sil;
    const auto plant = sim::make_plant(c.plant);
    const auto with_fixed = sim::run_sil<S, FixedNetworks, A>(sil_setup(c, *plant, bytes, c.x0, c.steps));
    CommandAgreement commands;
    for (std::size_t k = 0; k < with_fixed.trajectory.rows.size(); ++k)
      commands.add(with_fixed.trajectory.rows[k].v, float_run.commands.col(static_cast<Eigen::Index>(k)), m);
    out["sil_ticks"] = commands.ticks;
    out["sil_cost_float"] = float_run.discounted_cost;
    out["sil_cost_fixed"] = with_fixed.discounted_cost;
    // Relative only against a positive cost (a start at the origin costs 0).
    out["sil_cost_relative_difference"] =
        float_run.discounted_cost > 0.0 ? json(with_fixed.discounted_cost / float_run.discounted_cost - 1.0) : json();
    out["sil_max_command_difference_same_side"] = commands.max_same_side;
    out["sil_ticks_across_band"] = commands.across_band;
  });
  return out;
}

}  // namespace adp::cli
