#include "pipeline.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <tuple>

#include "adp/app/realtime.hpp"
#include "adp/blob_reader.hpp"
#include "adp/fixed_networks.hpp"
#include "adp/sim/sil.hpp"
#include "adp/verify/optimal.hpp"
#include "artifacts.hpp"
#include "blob_io.hpp"
#include "collect.hpp"
#include "fixed_point.hpp"
#include "shapes.hpp"

namespace adp::cli {

using Eigen::MatrixXd;
using Eigen::VectorXd;

// ---------------------------------------------------------------- identify

Identified identify_stage(const Config& c, const DataLog& log) {
  if (log.n != c.n || log.m != c.m)
    throw std::runtime_error("data log has n=" + std::to_string(log.n) + " m=" + std::to_string(log.m) +
                             ", the config's plant n=" + std::to_string(c.n) + " m=" + std::to_string(c.m));
  trainer::IdentifyOptions o;
  o.command_min = c.command_min;
  o.command_max = c.command_max;
  o.r_diag = c.R.diagonal();
  o.dead_zone.hidden = c.dead_zone_hidden;
  o.dead_zone.table_points = c.lut_points;
  o.dead_zone.n_star = c.n_star;
  o.dead_zone.init_seed = c.seed + 10;
  o.model.hidden = c.model_hidden;
  o.model.holdout_fraction = c.collect_holdout;
  o.model.split_seed = c.seed + 20;
  o.model.init_seed = c.seed + 30;
  Identified out{trainer::identify(log.X, log.V, log.U, log.Xnext, o), VectorXd()};
  out.max_increment = (log.Xnext - log.X).cwiseAbs().rowwise().maxCoeff();
  return out;
}

json identify_report(const Identified& id) {
  json dz = json::array();
  for (const auto& d : id.id.dead_zone)
    dz.push_back(json{{"b_l", d.model.b_l()},
                      {"b_r", d.model.b_r()},
                      {"output_min", d.table.u_min},
                      {"output_max", d.table.u_max},
                      {"output_rms", d.output_rms},
                      {"fit_iterations", d.fit.iterations}});
  const auto& mi = id.id.model;
  return json{{"dead_zone", dz},
              {"model",
               {{"holdout_rms", mi.holdout_rms_total},
                {"increment_rms", mi.increment_rms_total},
                {"holdout_relative", mi.holdout_rms_total / mi.increment_rms_total},
                {"train_samples", mi.train_samples},
                {"holdout_samples", mi.holdout_samples},
                {"fit_iterations", mi.fit.iterations}}}};
}

json identified_to_json(const Identified& id) {
  json j = identification_to_json(id.id);
  j["max_increment"] = std::vector<double>(id.max_increment.data(), id.max_increment.data() + id.max_increment.size());
  return j;
}

Identified identified_from_json(const json& j, const Config& c) {
  try {
    Identified out{identification_from_json(j), VectorXd()};
    const auto mi = j.at("max_increment").get<std::vector<double>>();
    out.max_increment = Eigen::Map<const VectorXd>(mi.data(), static_cast<Eigen::Index>(mi.size()));
    if (out.id.model.model.n() != c.n || out.id.model.model.m() != c.m ||
        static_cast<int>(out.id.dead_zone.size()) != c.m || out.max_increment.size() != c.n)
      throw std::runtime_error("identification does not match the config's plant dimensions");
    return out;
  } catch (const json::exception& e) {
    throw std::runtime_error(std::string("malformed identification: ") + e.what());
  }
}

// ---------------------------------------------------------------- train

hdp::Options hdp_options(const Config& c) {
  hdp::Options o;
  o.gamma = c.gamma;
  o.Q = c.Q;
  o.r_diag = c.R.diagonal();
  o.n_star = c.n_star;
  o.critic_hidden = c.critic_hidden;
  o.action_hidden = c.action_hidden;
  o.optimizer = c.train_optimizer;
  o.critic_learning_rate = c.critic_learning_rate;
  o.action_learning_rate = c.action_learning_rate;
  o.iterations = c.iterations;
  o.until_converged = c.until_converged;
  o.max_iterations = c.max_iterations;
  o.seed = c.seed + 40;
  o.state_offset = 0.5 * (c.train_min + c.train_max);
  o.state_scale = (2.0 * VectorXd::Ones(c.n)).cwiseQuotient(c.train_max - c.train_min);
  return o;
}

hdp::Result train_stage(const Config& c, const Identified& id, const DataLog& log) {
  const Eigen::Index holdout = std::max<Eigen::Index>(50, c.train_samples / 5);
  if (log.size() < c.train_samples + holdout)
    throw std::runtime_error("data log has " + std::to_string(log.size()) + " rows; training needs " +
                             std::to_string(c.train_samples + holdout) + " (train.samples plus a fifth held out)");
  // The log's rows are independent draws: the first rows train, the last are held out.
  const MatrixXd train = log.X.leftCols(c.train_samples);
  const MatrixXd hold = log.X.rightCols(holdout);
  return hdp::train(hdp_problem(id.id), hdp_options(c), train, hold, c.x0);
}

// ---------------------------------------------------------------- export

namespace {

std::vector<float> floats(const VectorXd& v) {
  std::vector<float> f(static_cast<std::size_t>(v.size()));
  for (Eigen::Index i = 0; i < v.size(); ++i) f[static_cast<std::size_t>(i)] = static_cast<float>(v(i));
  return f;
}

// Limits rounded to float towards the inside of [lo, hi], so the firmware's
// float limits never leave a range the double config guarantees.
std::vector<float> inward(const VectorXd& v, bool lower) {
  std::vector<float> f = floats(v);
  for (std::size_t i = 0; i < f.size(); ++i) {
    const double want = v(static_cast<Eigen::Index>(i));
    if (lower && static_cast<double>(f[i]) < want) f[i] = std::nextafter(f[i], std::numeric_limits<float>::infinity());
    if (!lower && static_cast<double>(f[i]) > want) f[i] = std::nextafter(f[i], -std::numeric_limits<float>::infinity());
  }
  return f;
}

std::vector<float> floats(const MatrixXd& M) {  // row-major
  std::vector<float> f;
  for (Eigen::Index r = 0; r < M.rows(); ++r)
    for (Eigen::Index k = 0; k < M.cols(); ++k) f.push_back(static_cast<float>(M(r, k)));
  return f;
}

// The four blocks of a trainer network, in the firmware's Dense order.
void put_network(blobio::Sections& s, const trainer::Mlp& net, blob::Section w1, blob::Section b1, blob::Section w2,
                 blob::Section b2) {
  const VectorXd& p = net.params();
  blobio::at(s, w1) = floats(VectorXd(p.segment(net.w1_offset(), net.b1_offset() - net.w1_offset())));
  blobio::at(s, b1) = floats(VectorXd(p.segment(net.b1_offset(), net.w2_offset() - net.b1_offset())));
  blobio::at(s, w2) = floats(VectorXd(p.segment(net.w2_offset(), net.b2_offset() - net.w2_offset())));
  blobio::at(s, b2) = floats(VectorXd(p.segment(net.b2_offset(), net.parameter_count() - net.b2_offset())));
}

// The real-time application's link budget (app/realtime.hpp) for the
// record as the firmware of this shape is built: refuses a config whose
// telemetry the line cannot carry.
template <class S>
void check_link_budget(const Config& c, const Params<S>& p) {
  const app::LinkBudget b = app::link_budget(p);
  if (b.fits) return;
  const std::size_t frame = app::telemetry_wire_bytes<S::n, S::m>();
  std::string want = b.min_decimation > 0
                         ? "set link.telemetry_decimation to at least " + std::to_string(b.min_decimation)
                         : "the status frames alone do not fit: raise link.baud";
  throw std::runtime_error(fmt::format(
      "{}: telemetry does not fit the link: {:.4g} frames/s of {} bytes and a status frame a second are {:.4g} bytes/s, "
      "{:.0f}% of {} baud carries {:.4g}; {}",
      c.path, b.frames_per_second, frame, b.bytes_per_second, 100.0 * app::kLinkShare, c.link_baud,
      b.capacity_bytes_per_second, want));
}

}  // namespace

MonitorLimits monitor_limits(const Config& c, const VectorXd& holdout_rms, const VectorXd& max_increment) {
  const VectorXd floor = VectorXd::Constant(c.n, c.residual_floor);
  return MonitorLimits{c.residual_sigmas * holdout_rms + floor, 2.0 * max_increment + floor,
                       c.bias_window * c.bias_sigmas * holdout_rms + floor};
}

std::vector<std::uint8_t> export_blob(const Config& c, const Identified& id, const hdp::Result& r) {
  using blob::Section;
  const hdp::Options o = hdp_options(c);
  const auto& model = id.id.model.model;
  blob::Dims d{static_cast<std::uint16_t>(c.n),
               static_cast<std::uint16_t>(c.m),
               static_cast<std::uint16_t>(r.action.hidden()),
               static_cast<std::uint16_t>(r.critic.hidden()),
               static_cast<std::uint16_t>(model.network().hidden()),
               static_cast<std::uint16_t>(c.lut_points)};
  blobio::Sections s;
  auto set = [&](Section id_, std::vector<float> v) { blobio::at(s, id_) = std::move(v); };
  set(Section::StateOffset, floats(o.state_offset));
  set(Section::StateScale, floats(o.state_scale));
  set(Section::EnvelopeMin, floats(c.fault_min));
  set(Section::EnvelopeMax, floats(c.fault_max));
  VectorXd umin(c.m), umax(c.m), neutral(c.m);
  std::vector<float> vpos, vneg, wpos, wneg;
  for (int j = 0; j < c.m; ++j) {
    const auto& dz = id.id.dead_zone[static_cast<std::size_t>(j)];
    const auto& t = dz.table;
    if (t.points() != c.lut_points)
      throw std::runtime_error("identified table has " + std::to_string(t.points()) + " points, the config " +
                               std::to_string(c.lut_points));
    umin(j) = t.u_min;
    umax(j) = t.u_max;
    // The neutral command: the middle of the identified dead band.
    neutral(j) = 0.5 * (dz.model.b_l() + dz.model.b_r());
    const auto a = floats(t.v_pos), b = floats(t.v_neg), cw = floats(t.w_pos), dw = floats(t.w_neg);
    vpos.insert(vpos.end(), a.begin(), a.end());
    vneg.insert(vneg.end(), b.begin(), b.end());
    wpos.insert(wpos.end(), cw.begin(), cw.end());
    wneg.insert(wneg.end(), dw.begin(), dw.end());
  }
  set(Section::OutputMin, floats(umin));
  set(Section::OutputMax, floats(umax));
  set(Section::ActionOutOffset, floats(r.action_out_offset));
  set(Section::ActionOutScale, floats(r.action_out_scale));
  set(Section::CommandMin, inward(c.command_min, true));
  set(Section::CommandMax, inward(c.command_max, false));
  set(Section::CommandNeutral, floats(neutral));
  set(Section::Gamma, {static_cast<float>(c.gamma)});
  set(Section::Q, floats(c.Q));
  set(Section::R, floats(c.R));
  put_network(s, r.action, Section::ActionW1, Section::ActionB1, Section::ActionW2, Section::ActionB2);
  put_network(s, r.critic, Section::CriticW1, Section::CriticB1, Section::CriticW2, Section::CriticB2);
  set(Section::CriticOutScale, {static_cast<float>(r.critic_scale)});
  set(Section::CriticOutOffset, {static_cast<float>(r.critic_offset)});
  set(Section::ModelInOffset, floats(model.in_offset()));
  set(Section::ModelInScale, floats(model.in_scale()));
  put_network(s, model.network(), Section::ModelW1, Section::ModelB1, Section::ModelW2, Section::ModelB2);
  set(Section::ModelOutOffset, floats(model.out_offset()));
  set(Section::ModelOutScale, floats(model.out_scale()));
  set(Section::LutVPos, vpos);
  set(Section::LutVNeg, vneg);
  set(Section::LutWPos, wpos);
  set(Section::LutWNeg, wneg);
  const MonitorLimits lim = monitor_limits(c, id.id.model.holdout_rms, id.max_increment);
  set(Section::ResidualLimit, floats(lim.residual));
  set(Section::SpikeLimit, floats(lim.spike));
  set(Section::BiasLimit, floats(lim.bias));
  set(Section::MonitorTicks, {static_cast<float>(c.residual_persist), static_cast<float>(c.fault_clear),
                              static_cast<float>(c.stuck_window), static_cast<float>(c.tick_budget),
                              static_cast<float>(c.bias_window)});
  std::uint32_t report_only = 0;
  for (const std::string& f : c.report_only)
    report_only |= fault_bit(f == "model_residual" ? FaultCode::ModelResidual : FaultCode::DeadlineMiss);
  set(Section::FaultReportOnly, {static_cast<float>(report_only)});
  std::vector<float> real_time(kRealTimeCount);
  real_time[kSamplePeriod] = static_cast<float>(c.sample_period);
  real_time[kTelemetryDecimation] = static_cast<float>(c.telemetry_decimation);
  real_time[kLinkBaud] = static_cast<float>(c.link_baud);
  set(Section::RealTime, real_time);
  std::vector<std::uint8_t> bytes = blobio::write(d, s);
  // Refuse to export what the firmware would refuse to arm with.
  bool checked = false;
  if (shipped(d)) {
    with_shape(d, [&](auto shape) {
      using S = decltype(shape);
      auto p = std::make_unique<Params<S>>();
      const blob::Status st = blob::load(bytes.data(), bytes.size(), *p);
      if (st != blob::Status::Ok)
        throw std::runtime_error(std::string("exported blob would be refused by the firmware: ") + blob::status_name(st));
      check_link_budget(c, *p);
      checked = true;
    });
  }
  if (!checked) blobio::read(bytes);  // header, length and CRC at least
  return bytes;
}

std::string header_file_name(const Config& c) { return "params_" + c.name + ".hpp"; }

std::string export_header(const Config& c, const std::vector<std::uint8_t>& bytes) {
  const blobio::Decoded dec = blobio::read(bytes);
  const blob::Dims& d = dec.dims;
  std::string ns;
  for (char ch : c.name) ns += std::isalnum(static_cast<unsigned char>(ch)) ? ch : '_';
  if (!ns.empty() && std::isdigit(static_cast<unsigned char>(ns[0]))) ns = "s" + ns;
  std::ostringstream os;
  os << "// Generated by `adp export` from the scenario '" << c.name << "'. Do not edit: regenerate.\n"
     << "// The controller's parameter blob as constant data, for baking into flash.\n"
     << "// Load it with adp::Controller<ParamsShape, Hal>::init(kParams, sizeof kParams).\n"
     << "#pragma once\n\n#include <cstdint>\n\n#include \"adp/params.hpp\"\n\n"
     << "namespace adp::baked::" << ns << " {\n\n"
     << "using ParamsShape = adp::Shape<" << d.n_states << ", " << d.m_inputs << ", " << d.action_hidden << ", "
     << d.critic_hidden << ", " << d.model_hidden << ", " << d.lut_points << ">;\n"
     << "inline constexpr std::uint32_t kParamsCrc = 0x" << std::hex
     << blob::read_u32(bytes.data() + bytes.size() - 4) << std::dec << "u;\n"
     << "alignas(4) inline constexpr std::uint8_t kParams[" << bytes.size() << "] = {";
  for (std::size_t i = 0; i < bytes.size(); ++i) {
    if (i % 16 == 0) os << "\n   ";
    os << " 0x" << std::hex << (bytes[i] < 16 ? "0" : "") << static_cast<unsigned>(bytes[i]) << std::dec << ",";
  }
  os << "\n};\n\n}  // namespace adp::baked::" << ns << "\n";
  return os.str();
}

// ---------------------------------------------------------------- fixed point

json fixed_point_report(const Config& c, const std::vector<std::uint8_t>& bytes, const SilRun& float_run,
                        int probes) {
  json out;
  const blobio::Decoded dec = blobio::read(bytes);
  with_shape(dec.dims, [&](auto shape) {
    using S = decltype(shape);
    constexpr int n = S::n, m = S::m;
    auto p = std::make_unique<Params<S>>();
    if (blob::load(bytes.data(), bytes.size(), *p) != blob::Status::Ok)
      throw std::runtime_error("fixed point: the blob does not load");
    auto nets = std::make_unique<typename FixedNetworks::template For<S>>();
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
    // The closed loop from x0 with the fixed backend, against the float run.
    const auto plant = sim::make_plant(c.plant);
    const auto with_fixed = sim::run_sil<S, FixedNetworks>(sil_setup(c, *plant, bytes, c.x0, c.steps));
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

// ---------------------------------------------------------------- sil

sim::SilSetup sil_setup(const Config& c, const sim::Plant& plant, const std::vector<std::uint8_t>& bytes,
                        const VectorXd& x0, int steps) {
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
  return setup;
}

SilRun sil_stage(const Config& c, const std::vector<std::uint8_t>& bytes, const VectorXd& x0, int steps) {
  const blobio::Decoded dec = blobio::read(bytes);
  if (dec.dims.n_states != c.n || dec.dims.m_inputs != c.m)
    throw std::runtime_error("parameter blob has " + dims_text(dec.dims) + ", the config's plant n=" +
                             std::to_string(c.n) + " m=" + std::to_string(c.m));
  const auto plant = sim::make_plant(c.plant);
  const sim::SilSetup setup = sil_setup(c, *plant, bytes, x0, steps);
  SilRun out;
  out.n = c.n;
  out.m = c.m;
  with_shape(dec.dims, [&](auto shape) {
    using S = decltype(shape);
    const auto res = sim::run_sil<S>(setup);
    out.states.resize(c.n, steps + 1);
    out.commands.resize(c.m, steps);
    out.outputs.resize(c.m, steps);
    out.utility.resize(steps);
    auto p = std::make_unique<Params<S>>();
    blob::load(bytes.data(), bytes.size(), *p);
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
    }
    out.states.col(steps) = res.final_state;
    out.discounted_cost = res.discounted_cost;
  });
  return out;
}

void write_sil_csv(const std::string& path, const SilRun& run) {
  sim::Trajectory t;
  t.n = run.n;
  t.m = run.m;
  for (Eigen::Index k = 0; k < run.commands.cols(); ++k)
    t.rows.push_back(sim::TrajectoryRow{static_cast<std::uint32_t>(k), run.states.col(k), run.commands.col(k),
                                        run.outputs.col(k)});
  sim::write_trajectory_csv(path, t);
}

json sil_summary(const Config& c, const SilRun& run) {
  const VectorXd xf = run.states.col(run.states.cols() - 1);
  json dz = json::array();
  for (const auto& z : c.dead_zone)
    dz.push_back(json{{"b_l", z.b_l}, {"b_r", z.b_r}, {"s_l", z.s_l}, {"a_l", z.a_l},
                      {"c_l", z.c_l}, {"s_r", z.s_r}, {"a_r", z.a_r}, {"c_r", z.c_r}});
  unsigned faulted = 0;
  for (unsigned f : run.fault) faulted += f != 0 ? 1u : 0u;
  return json{{"scenario", c.name},
              {"plant", c.plant},
              {"dead_zone", dz},
              {"steps", run.commands.cols()},
              {"gamma", c.gamma},
              {"discounted_cost", run.discounted_cost},
              {"final_state", std::vector<double>(xf.data(), xf.data() + xf.size())},
              {"faulted_ticks", faulted}};
}

// ---------------------------------------------------------------- verify

std::vector<VectorXd> grid_states(const Config& c, int g) { return verify::grid_initial_states(g, c.n); }

json verify_at(const Config& c, const std::vector<std::uint8_t>& blob, const VectorXd& x0, int grid) {
  json out = verify_stage(c, blob, {x0}, false);
  if (grid > 0) {
    json g = verify_stage(c, blob, grid_states(c, grid), true);
    out["eta"] = g["eta"];
    out["mean_gap"] = g["mean_gap"];
    out["grid"] = std::move(g);
  }
  return out;
}

std::string cost_text(const json& cost) {
  return cost.is_null() ? std::string("diverges") : fmt::format("{:.10g}", cost.get<double>());
}

json verify_stage(const Config& c, const std::vector<std::uint8_t>& bytes, const std::vector<VectorXd>& x0s,
                  bool grid) {
  if (!(c.gamma < 1.0)) throw std::runtime_error("verify needs gamma < 1 (a finite horizon with gamma^N < 1e-12)");
  const auto plant = sim::make_plant(c.plant);
  const verify::Problem problem =
      verify::dead_zone_problem(c.Q, c.R.diagonal(), c.dead_zone, c.command_min, c.command_max, c.gamma);
  const int N = verify::horizon(c.gamma);
  json points = json::array();
  std::vector<double> eta_j0, eta_jpi, eta_vstar;
  double sum_gap = 0;
  for (const VectorXd& x0 : x0s) {
    const verify::OptimalResult opt = verify::optimal_cost(*plant, problem, x0);
    const verify::Rollout zero = verify::policy_cost(*plant, problem, x0, [&](const VectorXd&) { return VectorXd::Zero(c.m); });
    const SilRun run = sil_stage(c, bytes, x0, N);
    const double jpi = verify::trajectory_cost(problem, run.states, run.outputs);
    // At the origin V* = Jpi = 0 and the gap is 0 by definition.
    const double gap = opt.cost > 0.0 ? jpi / opt.cost - 1.0 : 0.0;
    // Zero control can diverge (example 1 is an undamped oscillator in
    // explicit Euler form): such a point has no finite J0 and stays out of eta.
    const bool zero_finite = std::isfinite(zero.cost);
    if (zero_finite) {
      eta_j0.push_back(zero.cost);
      eta_jpi.push_back(jpi);
      eta_vstar.push_back(opt.cost);
    }
    sum_gap += gap;
    points.push_back(json{{"x0", std::vector<double>(x0.data(), x0.data() + x0.size())},
                          {"optimal_cost", opt.cost},
                          {"zero_control_cost", zero_finite ? json(zero.cost) : json(nullptr)},
                          {"zero_control_diverges", !zero_finite},
                          {"policy_cost", jpi},
                          {"critic_value", run.critic_value.front()},
                          {"gap", gap},
                          {"optimal_first_control", std::vector<double>(opt.first_control.data(), opt.first_control.data() + c.m)},
                          {"policy_first_control", std::vector<double>(run.outputs.data(), run.outputs.data() + c.m)},
                          {"optimiser_converged", opt.converged},
                          {"optimiser_kkt_residual", opt.kkt_residual}});
  }
  json out{{"scenario", c.name}, {"gamma", c.gamma}, {"horizon", N}, {"points", points}};
  if (grid) {
    // eta is undefined where the optimum gains nothing over zero control.
    double eta = std::numeric_limits<double>::quiet_NaN();
    try {
      if (!eta_j0.empty()) eta = verify::eta(eta_j0, eta_jpi, eta_vstar);
    } catch (const std::invalid_argument&) {
    }
    out["eta"] = std::isfinite(eta) ? json(eta) : json(nullptr);
    out["eta_points"] = eta_j0.size();
    out["mean_gap"] = sum_gap / static_cast<double>(x0s.size());
    out["grid_points"] = x0s.size();
  }
  return out;
}

// ---------------------------------------------------------------- run

namespace {

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

void run_all(const Config& c, const std::string& out_dir) {
  namespace fs = std::filesystem;
  const fs::path final_dir(out_dir);
  const fs::path dir = fs::path(out_dir + ".partial");
  fs::remove_all(dir);
  fs::create_directories(dir);
  json timings = json::object();
  auto t_all = std::chrono::steady_clock::now();

  auto t = std::chrono::steady_clock::now();
  const DataLog log = collect(c, c.collect_samples, c.seed);
  write_datalog((dir / "log.csv").string(), log);
  timings["collect"] = seconds_since(t);

  t = std::chrono::steady_clock::now();
  const Identified id = identify_stage(c, log);
  write_json((dir / "identified.json").string(), identified_to_json(id));
  timings["identify"] = seconds_since(t);

  t = std::chrono::steady_clock::now();
  const hdp::Result trained = train_stage(c, id, log);
  write_json((dir / "trained.json").string(), hdp_to_json(trained));
  timings["train"] = seconds_since(t);

  t = std::chrono::steady_clock::now();
  const std::vector<std::uint8_t> bytes = export_blob(c, id, trained);
  blobio::write_file_atomic((dir / "params.bin").string(), bytes);
  write_text_atomic((dir / header_file_name(c)).string(), export_header(c, bytes));
  timings["export"] = seconds_since(t);

  t = std::chrono::steady_clock::now();
  const SilRun run = sil_stage(c, bytes, c.x0, c.steps);
  write_sil_csv((dir / "trajectory.csv").string(), run);
  json sil = sil_summary(c, run);
  write_json((dir / "sil.json").string(), sil);
  timings["sil"] = seconds_since(t);

  t = std::chrono::steady_clock::now();
  json verify = verify_at(c, bytes, c.x0, c.grid > 1 ? c.grid : 0);
  const json grid = c.grid > 1 ? verify["grid"] : json();
  write_json((dir / "verify.json").string(), verify);
  timings["verify"] = seconds_since(t);

  const json iterations = hdp_to_json(trained)["history"];
  bool monotone = true;
  for (const auto& it : trained.history) monotone = monotone && it.nondecreasing;
  const json& p0 = verify["points"][0];
  const double critic_x0 = trained.value(c.x0, hdp_options(c));
  json report{{"scenario", c.name},
              {"config", c.path},
              {"identify", identify_report(id)},
              {"train",
               {{"optimizer", c.train_optimizer},
                {"iterations", trained.iterations},
                {"stop_reason", trained.stop_reason},
                {"value_nondecreasing", monotone},
                {"critic_value_x0", critic_x0},
                {"history", iterations}}},
              {"sil", sil},
              {"fixed_point", fixed_point_report(c, bytes, run, 20000)},
              {"verify",
               {{"optimal_cost", p0["optimal_cost"]},
                {"zero_control_cost", p0["zero_control_cost"]},
                {"policy_cost", p0["policy_cost"]},
                {"gap", p0["gap"]},
                {"critic_error", critic_x0 / p0["optimal_cost"].get<double>() - 1.0}}},
              {"timings", timings}};
  if (c.grid > 1) {
    report["verify"]["eta"] = grid["eta"];
    report["verify"]["mean_gap"] = grid["mean_gap"];
  }
  timings["total_before_figures"] = seconds_since(t_all);
  report["timings"] = timings;
  write_json((dir / "report.json").string(), report);

  t = std::chrono::steady_clock::now();
  const std::string plot = std::string(ADP_SOURCE_DIR) + "/tools/plot.py";
  const std::string cmd = "/usr/bin/python3 '" + plot + "' '" + dir.string() + "' > '" + (dir / "plot.log").string() + "' 2>&1";
  if (std::system(cmd.c_str()) != 0)
    throw std::runtime_error("figures failed: see " + (final_dir / "plot.log").string() + " after rerun (" + cmd + ")");
  fs::remove(dir / "plot.log");
  const double t_fig = seconds_since(t);

  fs::remove_all(final_dir);
  fs::rename(dir, final_dir);

  const auto& dz = id.id.dead_zone;
  fmt::print("adp run: {} ({}), results in {}\n", c.name, c.plant, final_dir.string());
  fmt::print("  {:<34} {:>14}\n", "quantity", "value");
  for (std::size_t j = 0; j < dz.size(); ++j) {
    const auto& truth = c.dead_zone[j];
    fmt::print("  {:<34} {:>7.4f} (true {:.4f})\n", fmt::format("b_l[{}] identified", j), dz[j].model.b_l(), truth.b_l);
    fmt::print("  {:<34} {:>7.4f} (true {:.4f})\n", fmt::format("b_r[{}] identified", j), dz[j].model.b_r(), truth.b_r);
  }
  fmt::print("  {:<34} {:>13.4f}%\n", "model held-out RMS / RMS increment",
             100.0 * id.id.model.holdout_rms_total / id.id.model.increment_rms_total);
  fmt::print("  {:<34} {:>14d}\n", "HDP iterations", trained.iterations);
  fmt::print("  {:<34} {:>14}\n", "V^i(x0) nondecreasing", monotone ? "yes" : "NO");
  fmt::print("  {:<34} {:>14.6g}\n", "critic V(x0)", critic_x0);
  fmt::print("  {:<34} {:>14.6g}\n", "V*(x0) (trajectory optimum)", p0["optimal_cost"].get<double>());
  fmt::print("  {:<34} {:>13.4f}%\n", "critic error at x0", 100.0 * (critic_x0 / p0["optimal_cost"].get<double>() - 1.0));
  fmt::print("  {:<34} {:>14}\n", "J0(x0) (zero control)", cost_text(p0["zero_control_cost"]));
  fmt::print("  {:<34} {:>14.6g}\n", "Jpi(x0) (exported policy, SIL)", p0["policy_cost"].get<double>());
  fmt::print("  {:<34} {:>13.4f}%\n", "gap Jpi/V* - 1 at x0", 100.0 * (p0["gap"].get<double>()));
  if (c.grid > 1) {
    fmt::print("  {:<34} {:>14}\n", fmt::format("eta over {}x{} grid ({} with finite J0)", c.grid, c.grid, grid["eta_points"].get<int>()),
               grid["eta"].is_null() ? std::string("n/a") : fmt::format("{:.5f}", grid["eta"].get<double>()));
    fmt::print("  {:<34} {:>13.4f}%\n", "mean gap over grid", 100.0 * (grid["mean_gap"].get<double>()));
  }
  fmt::print("  stage seconds: collect {:.2f}, identify {:.2f}, train {:.2f} ({:.3f}/iteration), export {:.2f}, sil {:.2f}, verify {:.2f}, figures {:.2f}\n",
             timings["collect"].get<double>(), timings["identify"].get<double>(), timings["train"].get<double>(),
             timings["train"].get<double>() / std::max(1, trained.iterations), timings["export"].get<double>(),
             timings["sil"].get<double>(), timings["verify"].get<double>(), t_fig);
}

}  // namespace adp::cli
