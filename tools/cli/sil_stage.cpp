// sil: the firmware controller on a blob in lockstep with the true plant.
#include "pipeline.hpp"

#include <fmt/core.h>
#include <fmt/format.h>

#include <cmath>

#include <memory>
#include <stdexcept>
#include <string>

#include "adp/blob_reader.hpp"
#include "adp/fault.hpp"
#include "adp/sim/sil.hpp"
#include "blob_io.hpp"
#include "provenance.hpp"
#include "shapes.hpp"

namespace adp::cli {

using Eigen::MatrixXd;
using Eigen::VectorXd;

sim::SilSetup sil_setup(const Config& c, const sim::Plant& plant, const std::vector<std::uint8_t>& bytes,
                        const VectorXd& x0, int steps, const WarmUp& warmup) {
  sim::SilSetup setup;
  setup.plant = &plant;
  setup.dead_zones = c.dead_zone;
  setup.v_min.assign(c.command_min.data(), c.command_min.data() + c.m);
  setup.v_max.assign(c.command_max.data(), c.command_max.data() + c.m);
  setup.blob = bytes.data();
  setup.blob_size = bytes.size();
  setup.x0 = x0;
  setup.steps = steps;
  setup.gamma = c.gamma;
  setup.Q = c.Q;
  setup.R = c.R;
  setup.output_sensor = c.adapt_output_sensor;
  setup.warmup = warmup.ticks;
  setup.warmup_restart = warmup.restart;
  setup.warmup_seed = warmup.seed;
  setup.warmup_min = c.train_min;
  setup.warmup_max = c.train_max;
  setup.keep_warmup_telemetry = warmup.keep;
  setup.warmup_ramp_from = warmup.ramp_from;
  setup.warmup_ramp = warmup.ramp;
  return setup;
}

namespace {

// b[2 j + s]: the blob's breakpoints (left, right) of input j.
template <int M>
Estimates estimates_of(const std::vector<AdaptationRecord<M>>& records, const std::vector<double>& b) {
  Estimates e;
  const auto ticks = static_cast<Eigen::Index>(records.size());
  constexpr Eigen::Index rows = 2 * static_cast<Eigen::Index>(M);
  e.gain.resize(rows, ticks);
  e.breakpoint.resize(rows, ticks);
  for (Eigen::Index k = 0; k < ticks; ++k) {
    const auto& r = records[static_cast<std::size_t>(k)];
    for (int j = 0; j < M; ++j)
      for (int s = 0; s < 2; ++s) {
        const Eigen::Index row = 2 * static_cast<Eigen::Index>(j) + s;
        e.gain(row, k) = r.gain[j][s];
        e.breakpoint(row, k) = b[static_cast<std::size_t>(row)] + r.shift[j][s];
      }
  }
  return e;
}

}  // namespace

SilRun sil_stage(const Config& c, const std::vector<std::uint8_t>& bytes, const VectorXd& x0, int steps,
                 const WarmUp& warmup) {
  require_simulator(c, "sil");
  const blobio::Decoded dec = blobio::read(bytes);
  if (dec.dims.n_states != c.n || dec.dims.m_inputs != c.m)
    throw std::runtime_error("parameter blob has " + dims_text(dec.dims) +
                             ", the config's plant n=" + std::to_string(c.n) + " m=" + std::to_string(c.m));
  const auto plant = sim::make_plant(c.plant);
  const sim::SilSetup setup = sil_setup(c, *plant, bytes, x0, steps, warmup);
  SilRun out;
  out.n = c.n;
  out.m = c.m;
  with_build(dec, [&](auto shape, auto adapt) {
    using S = decltype(shape);
    using A = decltype(adapt);
    const auto res = sim::run_sil<S, FloatNetworks, A>(setup);
    out.adaptive = A::active;
    out.warmup_held_ticks = res.warmup_held_ticks;
    out.warmup_held_by_fault = res.warmup_held_by_fault;
    // The host's copy of the parameters: the critic's values and the
    // breakpoints the estimates are shifts of.
    auto p = std::make_unique<Params<S>>();
    const blob::Status loaded = blob::load(bytes.data(), bytes.size(), *p);
    if (loaded != blob::Status::Ok)  // the controller accepted it above: the same bytes cannot fail here
      throw std::logic_error(std::string("the host's copy of the blob did not load: ") + blob::status_name(loaded));
    if constexpr (A::active) {
      std::vector<double> b;
      for (int j = 0; j < S::m; ++j) {
        b.push_back(p->table[j].v_neg[0]);
        b.push_back(p->table[j].v_pos[0]);
      }
      out.estimates = estimates_of(res.adaptation, b);
      out.warmup_estimates = estimates_of(res.warmup_adaptation, b);
    }
    out.states.resize(c.n, steps + 1);
    out.commands.resize(c.m, steps);
    out.outputs.resize(c.m, steps);
    out.utility.resize(steps);
    for (int k = 0; k < steps; ++k) {
      const auto& row = res.trajectory.rows[static_cast<std::size_t>(k)];
      out.states.col(k) = row.x;
      out.commands.col(k) = row.v;
      out.outputs.col(k) = row.u;
      out.utility(k) = sim::stage_cost(setup, row.x, row.u);
      float x[S::n];
      for (int i = 0; i < S::n; ++i) x[i] = static_cast<float>(row.x(i));
      out.critic_value.push_back(static_cast<double>(p->value(x)));
      out.fault.push_back(res.telemetry[static_cast<std::size_t>(k)].fault);
      out.held.push_back(
          sim::holding(res.telemetry[static_cast<std::size_t>(k)], static_cast<std::uint32_t>(p->fault_report_only))
              ? 1u
              : 0u);
    }
    out.states.col(steps) = res.final_state;
    out.discounted_cost = res.discounted_cost;
  });
  out.cost_to_go.resize(steps);
  double to_go = 0.0;
  for (int k = steps - 1; k >= 0; --k) out.cost_to_go(k) = to_go = out.utility(k) + c.gamma * to_go;
  return out;
}

std::string sil_csv(const Config& c, const SilRun& run) {
  sim::Trajectory t;
  t.n = run.n;
  t.m = run.m;
  for (Eigen::Index k = 0; k < run.commands.cols(); ++k)
    t.rows.push_back(
        sim::TrajectoryRow{static_cast<std::uint32_t>(k), run.states.col(k), run.commands.col(k), run.outputs.col(k)});
  const auto column = [](const Eigen::VectorXd& v) { return std::vector<double>(v.data(), v.data() + v.size()); };
  t.extra_names = {"utility", "critic_value", "cost_to_go"};
  t.extra = {column(run.utility), run.critic_value, column(run.cost_to_go)};
  const VectorXd x0 = run.states.col(0);
  return csv_provenance_line(c, "sil",
                             fmt::format("x0 [{}], {} ticks", fmt::join(x0.data(), x0.data() + x0.size(), ", "),
                                         run.commands.cols())) +
         sim::trajectory_csv(t);
}

json ticks_by_fault(const std::vector<long long>& by) {
  json out = json::object();
  for (std::size_t f = 1; f < by.size(); ++f)
    if (by[f] > 0) out[fault_name(static_cast<FaultCode>(f))] = by[f];
  return out;
}

json sil_summary(const Config& c, const SilRun& run) {
  for (Eigen::Index k = 0; k < run.states.cols(); ++k)
    if (!run.states.col(k).allFinite() || (k < run.utility.size() && !std::isfinite(run.utility(k))))
      throw std::runtime_error("sil: the closed loop diverged: the state left the range of double at tick " +
                               std::to_string(k));
  if (!std::isfinite(run.discounted_cost))
    throw std::runtime_error("sil: the discounted cost is not finite (the closed loop diverged)");
  const VectorXd xf = run.states.col(run.states.cols() - 1);
  json dz = json::array();
  for (const auto& z : c.dead_zone)
    dz.push_back(json{{"b_l", z.b_l},
                      {"b_r", z.b_r},
                      {"s_l", z.s_l},
                      {"a_l", z.a_l},
                      {"c_l", z.c_l},
                      {"s_r", z.s_r},
                      {"a_r", z.a_r},
                      {"c_r", z.c_r}});
  unsigned faulted = 0, held = 0;
  for (unsigned f : run.fault) faulted += f != 0 ? 1u : 0u;
  for (unsigned h : run.held) held += h;
  json adaptation = nullptr;
  if (run.adaptive) {
    const Estimates& e = run.estimates;
    json inputs = json::array();
    for (int j = 0; j < c.m; ++j) {
      const Eigen::Index last = e.gain.cols() - 1;
      const Eigen::Index l = 2 * static_cast<Eigen::Index>(j), r = l + 1;  // the left and right side's rows
      inputs.push_back(json{{"gain_l", last >= 0 ? e.gain(l, last) : 1.0},
                            {"gain_r", last >= 0 ? e.gain(r, last) : 1.0},
                            {"b_l", last >= 0 ? json(e.breakpoint(l, last)) : json(nullptr)},
                            {"b_r", last >= 0 ? json(e.breakpoint(r, last)) : json(nullptr)}});
    }
    adaptation = json{{"final_estimates", inputs}, {"output_sensor", c.adapt_output_sensor}};
  }
  return json{{"provenance", provenance(c, "sil", Stage::Export)},
              {"scenario", c.name},
              {"adaptive", run.adaptive},
              {"adaptation", adaptation},
              {"held_ticks", held},
              {"plant", c.plant},
              {"dead_zone", dz},
              {"steps", run.commands.cols()},
              {"gamma", c.gamma},
              {"discounted_cost", run.discounted_cost},
              {"final_state", std::vector<double>(xf.data(), xf.data() + xf.size())},
              {"faulted_ticks", faulted}};
}

}  // namespace adp::cli
