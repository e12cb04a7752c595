#include "config.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <set>
#include <sstream>
#include <stdexcept>

#include "adp/files/files.hpp"
#include "adp/format.hpp"
#include "coverage.hpp"
#include "resources.hpp"
#include "shapes.hpp"
#include "text.hpp"
#include "toml_read.hpp"

namespace adp::cli {

namespace {

using toml_read::fail;
using toml_read::Table;

// A noise sigma or a quantisation step: a number for every entry, or an
// array of `count` numbers; each 0 (none) or in [1e-12, 1e6].
Eigen::VectorXd get_noise_or_step(Table& t, const std::string& key, int count) {
  const toml::node* n = t.find(key);
  Eigen::VectorXd v = Eigen::VectorXd::Zero(count);
  if (n == nullptr) return v;
  if (n->as_array() != nullptr) v = t.vector(key, n, count);
  else v.setConstant(t.number(key, n));
  // A noise or a step past 1e6, or a step under 1e-12 (a quantiser that
  // divides by it), gives a log of infinities.
  const bool ok = v.allFinite() && ((v.array() == 0) || (v.array() >= 1e-12 && v.array() <= 1e6)).all();
  if (!ok)
    fail(t.file(), n,
         "'" + t.qualified(key) + "' must be 0 or in [1e-12, 1e6] (a number, or an array of " + std::to_string(count) +
             ")");
  return v;
}

sim::DeadZone read_dead_zone(const std::string& file, const toml::node& node, const std::string& where) {
  const toml::table* t = node.as_table();
  if (t == nullptr) fail(file, &node, "'" + where + "' entries must be tables");
  Table d(file, *t, where);
  sim::DeadZone z = sim::DeadZone::paper_linear();
  const std::string preset = d.get_string("preset", "", {"paper-linear", "paper-nonlinear"});
  if (preset == "paper-nonlinear") z = sim::DeadZone::paper_nonlinear();
  z.b_l = d.get_number("b_l", z.b_l);
  z.b_r = d.get_number("b_r", z.b_r);
  z.s_l = d.get_number("s_l", z.s_l);
  z.a_l = d.get_number("a_l", z.a_l);
  z.c_l = d.get_number("c_l", z.c_l);
  z.s_r = d.get_number("s_r", z.s_r);
  z.a_r = d.get_number("a_r", z.a_r);
  z.c_r = d.get_number("c_r", z.c_r);
  d.finish();
  if (!(z.b_l < 0.0 && z.b_r > 0.0)) fail(file, &node, "'" + where + "' needs b_l < 0 < b_r");
  return z;
}

CollectSettings read_collect(Table& t, int n, int m, const std::string& file) {
  CollectSettings k;
  k.source = file;
  k.mode = t.get_string("mode", k.mode, {"states", "trajectory", "closed_loop"});
  k.samples = t.get_int("samples", k.samples, kMinLogRows, 10000000);
  k.episode_length = t.get_int("episode_length", k.episode_length, 2, 100000000);
  k.start = t.get_string("start", k.start, {"rest", "random"});
  k.signal = t.get_string("signal", k.signal, {"hold", "prbs", "multisine"});
  k.hold_min = t.get_int("hold_min", k.hold_min, 1, 1000000);
  k.hold_max = t.get_int("hold_max", std::max(k.hold_max, k.hold_min), k.hold_min, 1000000);
  k.amplitude = t.get_number("amplitude", k.amplitude);
  if (!(k.amplitude > 0 && k.amplitude <= 1)) fail(file, t.find("amplitude"), "'collect.amplitude' must be in (0, 1]");
  k.controller = t.get_string("controller", k.controller, {"linear", "blob"});
  if (t.find("feedback") != nullptr) k.feedback = t.need_matrix("feedback", m, n);
  if (const toml::node* p = t.find("params")) {
    k.params = t.string("params", p, {});
    if (k.params.empty()) fail(file, p, "'collect.params' must name a params.bin");
    const std::filesystem::path rel(k.params);
    if (rel.is_relative()) k.params = (std::filesystem::path(file).parent_path() / rel).string();
  }
  k.dither = t.get_number("dither", k.dither);
  if (!(k.dither >= 0 && k.dither <= 1)) fail(file, t.find("dither"), "'collect.dither' must be in [0, 1]");
  k.sensor_noise = get_noise_or_step(t, "sensor_noise", n);
  k.sensor_resolution = get_noise_or_step(t, "sensor_resolution", n);
  k.output_noise = get_noise_or_step(t, "output_noise", m);
  k.output_resolution = get_noise_or_step(t, "output_resolution", m);
  k.layout = t.get_string("layout", k.layout, {"transitions", "per_tick"});
  // Per-tick rows build a transition from each pair of consecutive rows of
  // a run; states mode makes every row a run of its own, so none.
  if (k.layout == "per_tick" && k.mode == "states")
    fail(file, t.find("layout"),
         "'collect.layout' = \"per_tick\" needs runs of consecutive ticks, and collect.mode = \"states\" makes "
         "every row a run of its own (no transition): set mode = \"trajectory\" or \"closed_loop\", or layout = "
         "\"transitions\"");
  t.finish();
  if (k.mode == "closed_loop") {
    if (k.controller == "linear" && k.feedback.size() == 0)
      fail(file, nullptr,
           "collect.mode = \"closed_loop\" with controller = \"linear\" needs 'collect.feedback' (" +
               std::to_string(m) + "x" + std::to_string(n) + ", v = -feedback x)");
    if (k.controller == "blob" && k.params.empty())
      fail(file, nullptr, "collect.mode = \"closed_loop\" with controller = \"blob\" needs 'collect.params'");
  }
  return k;
}

// The node at a dotted path, for the line of an error (nullptr if absent).
const toml::node* node_at(const toml::table& root, const char* path) { return root.at_path(path).node(); }

std::string num(double v) { return number_text(v); }

// Values each stage can take, checked across keys once everything is read.
void check_limits(const Config& c, const toml::table& root, const ConfigUse& use) {
  const std::string& path = c.path;
  // The stage cost over the fault envelope and the command limits.
  double xqx = 0.0, w = 0.0;
  for (int i = 0; i < c.n; ++i)
    for (int k = 0; k < c.n; ++k) {
      const double xi = std::max(std::fabs(c.fault_min(i)), std::fabs(c.fault_max(i)));
      const double xk = std::max(std::fabs(c.fault_min(k)), std::fabs(c.fault_max(k)));
      xqx += std::fabs(c.Q(i, k)) * xi * xk;
      if (std::fabs(c.Q(i, k)) > 1e30) fail(path, node_at(root, "cost.Q"), "'cost.Q' entries must lie within +-1e30");
    }
  for (int j = 0; j < c.m; ++j) {
    const double v = std::max(std::fabs(c.command_min(j)), std::fabs(c.command_max(j)));
    // Without a simulator the actuator's output is bounded by the command's
    // magnitude here (the identified dead-zone is not known at load).
    double u = v;
    if (c.has_simulator()) {
      const auto& z = c.dead_zone[static_cast<std::size_t>(j)];
      u = std::max(std::fabs(z.output(c.command_min(j))), std::fabs(z.output(c.command_max(j))));
    }
    if (!(c.R(j, j) >= 1e-30 && c.R(j, j) <= 1e30))
      fail(path, node_at(root, "cost.R"), "'cost.R' diagonal entries must lie in [1e-30, 1e30] (float32 in the blob)");
    w += 2.0 * c.R(j, j) * u * v;
  }
  if (!(xqx + w <= kMaxStageCost))
    fail(path, node_at(root, "cost.Q"),
         "the stage cost x'Qx + W(u) reaches " + num(xqx + w) +
             " over the fault envelope and the command limits, more than the 1e30 float32 carries safely: "
             "cost.Q, cost.R or the envelope is too large");
  for (int i = 0; i < c.n; ++i)
    if (!(c.x0(i) >= c.fault_min(i) && c.x0(i) <= c.fault_max(i)))
      fail(path, node_at(root, "run.x0"),
           "'run.x0' lies outside the fault envelope (envelope.fault_min/max) in state " + std::to_string(i + 1) +
               ": the controller would hold its safe state from the first tick");
  if (use.verify || use.run) {
    const toml::node* g = node_at(root, "cost.gamma");
    if (!(c.gamma < 1.0))
      fail(path, g, "'cost.gamma' = 1: verify needs gamma < 1 (its horizon is the N with gamma^N < 1e-12)");
    int N = 0;
    for (double p = 1.0; p >= 1e-12 && N <= kMaxVerifyHorizon; p *= c.gamma) ++N;
    if (N > kMaxVerifyHorizon)
      fail(path, g,
           "'cost.gamma' = " + num(c.gamma) + ": verify's horizon (gamma^N < 1e-12) would be more than " +
               std::to_string(kMaxVerifyHorizon) + " steps; verify takes gamma up to 0.99972");
  }
  if (use.controller || use.run) {
    const blob::Dims d{static_cast<std::uint16_t>(c.n),
                       static_cast<std::uint16_t>(c.m),
                       static_cast<std::uint16_t>(c.action_hidden),
                       static_cast<std::uint16_t>(c.critic_hidden),
                       static_cast<std::uint16_t>(c.model_hidden),
                       static_cast<std::uint16_t>(c.lut_points)};
    if (!shipped(d)) {
      const toml::node* at = node_at(root, "networks.lut_points");
      if (at == nullptr) at = node_at(root, "networks");
      fail(path, at,
           "no controller is compiled into adp for the networks and table of this config (" + dims_text(d) +
               "); the shapes compiled: " + shipped_text() + " (tools/cli/shapes.hpp)");
    }
  }
  if (use.run && !use.log) {
    const int holdout = train_holdout_rows(c.train_samples);
    const int need = std::max(kMinLogRows, c.train_samples + holdout);
    if (c.collect.samples < need) {
      const toml::node* at = c.collect.source == path ? node_at(root, "collect.samples") : nullptr;
      fail(c.collect.source, at,
           "'collect.samples' = " + std::to_string(c.collect.samples) +
               " is too few for adp run: training takes train.samples = " + std::to_string(c.train_samples) +
               " rows and holds out " + std::to_string(holdout) + " more, so it needs at least " +
               std::to_string(need));
    }
  }
}

}  // namespace

bool plain_name(const std::string& name) {
  if (name.empty() || name.size() >= 64 || name[0] == '.') return false;
  return std::all_of(name.begin(), name.end(), [](char ch) {
    return (ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z') || (ch >= '0' && ch <= '9') || ch == '-' || ch == '_' ||
           ch == '.';
  });
}

void require_simulator(const Config& c, const std::string& verb) {
  if (!c.has_simulator())
    throw std::runtime_error(verb + " needs the config's simulator ([plant] model); " + printable(c.path) +
                             " names none");
}

Config load_config(const std::string& path, const ConfigUse& use, const std::string& collect_file) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw std::runtime_error(printable(path) + ": no such config file");
  const std::string text = files::read_file(path, input_limits().config, "config", input_limit_hint());
  const toml::table root = toml_read::parse(text, path);
  Config c;
  c.path = path;
  Table top(path, root, "");
  const bool named = top.find("name") != nullptr;
  c.name = top.get_string("name", std::filesystem::path(path).stem().string(), {});
  if (!plain_name(c.name)) {
    const std::string rule =
        "a plain file name (letters, digits, '-', '_', '.', not starting with a dot, at most 63 "
        "bytes): it names the output folder and the header";
    if (named) fail(path, top.find("name"), "'name' = '" + printable(c.name) + "' is not " + rule);
    fail(path, nullptr,
         "the config's name '" + printable(c.name) + "' (from its file name) is not " + rule +
             "; add name = \"...\" to the config");
  }
  c.seed = static_cast<std::uint64_t>(top.get_int("seed", 1, 0, 2147483647));

  {
    Table t = top.sub("plant", true);
    std::set<std::string> names;
    for (const auto& nm : sim::plant_names()) names.insert(nm);
    c.plant = t.get_string("model", "", names);
    const toml::node* states = t.find("states");
    const toml::node* inputs = t.find("inputs");
    if (!c.plant.empty()) {
      if (states != nullptr || inputs != nullptr)
        fail(path, states != nullptr ? states : inputs,
             "'plant.states' and 'plant.inputs' are for a config without a simulator: plant.model fixes them");
      auto p = sim::make_plant(c.plant);
      c.n = p->n();
      c.m = p->m();
    } else {
      if (states == nullptr || inputs == nullptr)
        fail(path, nullptr,
             "[plant] needs 'model' (a simulator) or 'states' and 'inputs' (the dimensions of a plant "
             "known only from its log)");
      c.n = t.get_int("states", 0, 1, 64);
      c.m = t.get_int("inputs", 0, 1, 16);
    }
    t.finish();
  }
  const int n = c.n, m = c.m;
  {
    Table t = top.sub("cost", true);
    const toml::node* g = t.need("gamma");
    c.gamma = t.number("gamma", g);
    if (!(c.gamma > 0.0 && c.gamma <= 1.0)) fail(path, g, "'cost.gamma' must be in (0, 1]");
    c.Q = t.need_matrix("Q", n, n);
    c.R = t.need_matrix("R", m, m);
    if (!c.Q.isApprox(c.Q.transpose()) || c.Q.selfadjointView<Eigen::Lower>().eigenvalues().minCoeff() < 0.0)
      fail(path, t.find("Q"), "'cost.Q' must be symmetric positive semidefinite");
    Eigen::LLT<Eigen::MatrixXd> llt(c.R);
    if (!c.R.isApprox(c.R.transpose()) || llt.info() != Eigen::Success)
      fail(path, t.find("R"), "'cost.R' must be symmetric positive definite");
    if (!c.R.isDiagonal()) fail(path, t.find("R"), "'cost.R' must be diagonal: W(u) is tabulated per input channel");
    c.n_star = t.get_int("n_star", 1000, 10, 1000000);
    t.finish();
  }
  {
    Table t = top.sub("actuator", true);
    c.command_min = t.need_vector("command_min", m);
    c.command_max = t.need_vector("command_max", m);
    for (int j = 0; j < m; ++j) {
      if (!(c.command_min(j) < c.command_max(j)))
        fail(path, t.find("command_min"), "command_min must be below command_max on " + channel_columns(j));
      if (std::max(std::fabs(c.command_min(j)), std::fabs(c.command_max(j))) > kMaxMagnitude)
        fail(path, t.find("command_min"), "command limits must lie within +-1e6 on " + channel_columns(j));
    }
    const toml::node* dz = c.has_simulator() ? t.need("dead_zone") : t.find("dead_zone");
    if (!c.has_simulator() && dz != nullptr)
      fail(path, dz, "'actuator.dead_zone' describes a simulator's actuator; this config has no plant.model");
    if (dz != nullptr) {
      const toml::array* a = dz->as_array();
      if (a == nullptr || static_cast<int>(a->size()) != m)
        fail(path, dz, "'actuator.dead_zone' must be an array of " + std::to_string(m) + " tables");
      for (std::size_t j = 0; j < a->size(); ++j)
        c.dead_zone.push_back(read_dead_zone(path, (*a)[j], "actuator.dead_zone[" + std::to_string(j) + "]"));
    }
    t.finish();
    for (int j = 0; j < m; ++j) {
      if (!c.has_simulator()) continue;
      const auto& z = c.dead_zone[static_cast<std::size_t>(j)];
      if (!(c.command_min(j) < z.b_l && z.b_r < c.command_max(j)))
        fail(path, t.find("command_min"), "command limits must lie outside the dead band of " + channel_columns(j));
      if (!z.monotone_on(c.command_min(j), c.command_max(j)))
        fail(path, dz, "dead-zone of " + channel_columns(j) + " is not monotone on the command limits");
    }
  }
  {
    Table t = top.sub("envelope", true);
    c.train_min = t.need_vector("train_min", n);
    c.train_max = t.need_vector("train_max", n);
    c.fault_min = t.need_vector("fault_min", n);
    c.fault_max = t.need_vector("fault_max", n);
    t.finish();
    for (int i = 0; i < n; ++i) {
      if (!(c.train_min(i) < c.train_max(i)))
        fail(path, t.find("train_min"), "train_min must be below train_max (state " + std::to_string(i + 1) + ")");
      if (!(c.fault_min(i) <= c.train_min(i) && c.train_max(i) <= c.fault_max(i)))
        fail(path, t.find("fault_min"), "the fault envelope must contain the training envelope");
      if (std::max(std::fabs(c.fault_min(i)), std::fabs(c.fault_max(i))) > kMaxMagnitude)
        fail(path, t.find("fault_min"), "envelope bounds must lie within +-1e6");
    }
  }
  {
    Table t = top.sub("collect", false);
    c.collect_max_transitions = t.get_int("max_transitions", c.collect_max_transitions, kMinLogRows, 10000000);
    c.collect = read_collect(t, n, m, path);
  }
  {
    Table t = top.sub("identify", false);
    IdentifySettings& d = c.identify;
    if (const toml::node* o = t.find("output_noise")) {
      if (o->is_string()) {
        t.string("output_noise", o, {"estimate"});
        d.output_noise = -1;
      } else {
        d.output_noise = t.number("output_noise", o);
        if (!(d.output_noise >= 0) || !std::isfinite(d.output_noise))
          fail(path, o, "'identify.output_noise' must be \"estimate\" or a sigma >= 0");
      }
    }
    d.confidence = t.get_number("confidence", d.confidence);
    if (!(d.confidence >= 0.5 && d.confidence < 1))
      fail(path, t.find("confidence"), "'identify.confidence' must be in [0.5, 1)");
    d.holdout = t.get_number("holdout", d.holdout);
    if (!(d.holdout > 0.0 && d.holdout < 0.9)) fail(path, t.find("holdout"), "'identify.holdout' must be in (0, 0.9)");
    d.holdout_block = t.get_int("holdout_block", d.holdout_block, 0, 100000000);
    d.max_bad_rows = t.get_number("max_bad_rows", d.max_bad_rows);
    if (!(d.max_bad_rows >= 0 && d.max_bad_rows < 0.5))
      fail(path, t.find("max_bad_rows"), "'identify.max_bad_rows' must be in [0, 0.5)");
    d.coverage_cells = t.get_int("coverage_cells", d.coverage_cells, 0, kMaxCellsPerState);
    if (d.coverage_cells == 1)
      fail(path, t.find("coverage_cells"),
           "'identify.coverage_cells' = 1 makes the whole envelope one cell, always covered; give 0 (chosen from "
           "the log's size) or at least 2");
    if (d.coverage_cells > 0 && std::pow(static_cast<double>(d.coverage_cells), n) > kMaxCells)
      fail(path, t.find("coverage_cells"),
           "'identify.coverage_cells' = " + std::to_string(d.coverage_cells) + " makes " +
               std::to_string(d.coverage_cells) + "^" + std::to_string(n) + " cells, more than " + num(kMaxCells));
    d.coverage_min_samples = t.get_int("coverage_min_samples", d.coverage_min_samples, 1, 1000000);
    t.finish();
  }
  {
    Table t = top.sub("networks", false);
    c.model_hidden = t.get_int("model_hidden", c.model_hidden, 1, 256);
    c.dead_zone_hidden = t.get_int("dead_zone_hidden", c.dead_zone_hidden, 1, 256);
    c.critic_hidden = t.get_int("critic_hidden", c.critic_hidden, 1, 256);
    c.action_hidden = t.get_int("action_hidden", c.action_hidden, 1, 256);
    c.lut_points = t.get_int("lut_points", c.lut_points, 2, 4096);
    t.finish();
  }
  const std::set<std::string> optimisers{"lm", "adam", "backprop"};
  {
    Table t = top.sub("train", false);
    c.train_optimizer = hdp::parse_optimizer(t.get_string("optimizer", hdp::to_string(c.train_optimizer), optimisers));
    c.critic_learning_rate = t.get_number("critic_learning_rate", c.critic_learning_rate);
    c.action_learning_rate = t.get_number("action_learning_rate", c.action_learning_rate);
    c.iterations = t.get_int("iterations", c.iterations, 1, 100000);
    c.until_converged = t.get_bool("until_converged", c.until_converged);
    c.max_iterations = t.get_int("max_iterations", std::max(c.iterations, 50), c.iterations, 100000);
    c.train_samples = t.get_int("samples", c.train_samples, 20, 1000000);
    c.coverage_margin = t.get_int("coverage_margin", c.coverage_margin, 0, 1000);
    c.critic_weight_floor = t.get_number("critic_weight_floor", c.critic_weight_floor);
    if (!(c.critic_weight_floor >= 1e-3 && c.critic_weight_floor <= 1e6))
      fail(path, t.find("critic_weight_floor"), "'train.critic_weight_floor' must be in [0.001, 1e6]");
    for (const auto& [key, lr] : {std::pair<std::string, double>{"critic_learning_rate", c.critic_learning_rate},
                                  {"action_learning_rate", c.action_learning_rate}})
      if (!(lr > 0.0 && lr < 10.0)) fail(path, t.find(key), "'train." + key + "' must be in (0, 10)");
    t.finish();
  }
  {
    Table t = top.sub("run", true);
    c.x0 = t.need_vector("x0", n);
    c.steps = t.get_int("steps", c.steps, 1, 10000000);
    c.grid = t.get_int("grid", c.grid, 1, 101);
    c.sample_period = t.need_number("sample_period");
    if (!(c.sample_period >= 1e-5 && c.sample_period <= 10.0))
      fail(path, t.find("sample_period"), "'run.sample_period' must be in [1e-5, 10] seconds");
    t.finish();
  }
  {
    Table t = top.sub("link", false);
    c.link_baud = t.get_int("baud", c.link_baud, 1200, 10000000);
    c.telemetry_decimation = t.get_int("telemetry_decimation", c.telemetry_decimation, 1, 1000000);
    t.finish();
  }
  {
    Table t = top.sub("monitor", false);
    c.residual_persist = t.get_int("residual_persist", c.residual_persist, 1, 1000000);
    c.fault_clear = t.get_int("fault_clear", c.fault_clear, 1, 1000000);
    c.stuck_window = t.get_int("stuck_window", c.stuck_window, 1, 1000000);
    c.tick_budget = t.get_int("tick_budget", c.tick_budget, 1, 10000000);
    c.residual_sigmas = t.get_number("residual_sigmas", c.residual_sigmas);
    c.residual_floor = t.get_number("residual_floor", c.residual_floor);
    if (!(c.residual_sigmas > 0.0) || !(c.residual_floor > 0.0))
      fail(path, nullptr, "'monitor.residual_sigmas' and 'monitor.residual_floor' must be positive");
    c.bias_window = t.get_int("bias_window", c.bias_window, 1, 1000000);
    c.bias_sigmas = t.get_number("bias_sigmas", c.bias_sigmas);
    if (!(c.bias_sigmas > 0.0)) fail(path, nullptr, "'monitor.bias_sigmas' must be positive");
    c.report_only = t.get_strings("report_only", {"model_residual", "deadline_miss", "adaptation_limit"});
    t.finish();
  }
  {
    Table t = top.sub("adapt", false);
    c.adapt = t.get_bool("enabled", c.adapt);
    c.adapt_forgetting = t.get_number("forgetting", c.adapt_forgetting);
    if (!(c.adapt_forgetting >= 0.5 && c.adapt_forgetting <= 1.0))
      fail(path, t.find("forgetting"), "'adapt.forgetting' must be in [0.5, 1]");
    c.adapt_covariance = t.get_number("covariance", c.adapt_covariance);
    // Bounds a float keeps: a covariance or gain under float's normal range
    // would reach the blob as 0 and be refused only at export.
    if (!(c.adapt_covariance >= 1e-6 && c.adapt_covariance <= 1e6))
      fail(path, t.find("covariance"), "'adapt.covariance' must be in [1e-6, 1e6]");
    c.adapt_edge_ticks = t.get_int("edge_ticks", c.adapt_edge_ticks, 1, 10000000);
    if (const toml::node* g = t.find("gain_range")) {
      const Eigen::VectorXd r = t.vector("gain_range", g, 2);
      if (!(r(0) >= 0.01 && r(0) <= 1.0 && r(1) >= 1.0 && r(1) <= 16.0))
        fail(path, g, "'adapt.gain_range' must be [min, max] with 0.01 <= min <= 1 <= max <= 16");
      c.adapt_gain_min = r(0);
      c.adapt_gain_max = r(1);
    }
    c.adapt_breakpoint_range = t.get_number("breakpoint_range", c.adapt_breakpoint_range);
    if (!(c.adapt_breakpoint_range >= 0.0 && c.adapt_breakpoint_range < 1.0))
      fail(path, t.find("breakpoint_range"), "'adapt.breakpoint_range' must be in [0, 1)");
    c.adapt_output_sensor = t.get_bool("output_sensor", c.adapt_output_sensor);
    t.finish();
  }
  top.finish();
  if (!collect_file.empty()) {
    if (!std::filesystem::exists(collect_file, ec))
      throw std::runtime_error(printable(collect_file) + ": no such log-kind file");
    const std::string ltext =
        files::read_file(collect_file, input_limits().config, "log-kind file", input_limit_hint());
    const toml::table lroot = toml_read::parse(ltext, collect_file);
    Table lt(collect_file, lroot, "");
    Table t = lt.sub("collect", true);
    c.collect = read_collect(t, c.n, c.m, collect_file);
    lt.finish();
  }
  check_limits(c, root, use);
  return c;
}

void check_in_envelope(const Config& c, const Eigen::VectorXd& x, const std::string& what) {
  for (int i = 0; i < c.n; ++i)
    if (!(x(i) >= c.fault_min(i) && x(i) <= c.fault_max(i)))
      throw std::runtime_error(what + ": x" + std::to_string(i + 1) + " = " + exact_text(x(i)) +
                               " lies outside the fault envelope [" + num(c.fault_min(i)) + ", " + num(c.fault_max(i)) +
                               "] (envelope.fault_min/max of " + c.name + ")");
}

Eigen::VectorXd parse_vector(const std::string& text, int expected, const std::string& what) {
  std::vector<double> vals;
  std::stringstream ss(text);
  std::string item;
  if (text.empty()) throw std::runtime_error(what + ": the list is empty");
  while (std::getline(ss, item, ',')) {
    // Spaces around a number are fine; a hexadecimal one (which stod reads) is not.
    const std::size_t b = item.find_first_not_of(' '), e = item.find_last_not_of(' ');
    item = b == std::string::npos ? std::string() : item.substr(b, e - b + 1);
    // strtod, not stod: a number beyond a double's range reads as inf (said
    // below), one below its normal range as itself.
    const bool hex = item.find_first_of("xX") != std::string::npos;
    char* end = nullptr;
    const double v = hex || item.empty() ? 0.0 : std::strtod(item.c_str(), &end);
    const std::size_t used = end == nullptr ? 0 : static_cast<std::size_t>(end - item.c_str());
    if (hex || used == 0 || used != item.size())
      throw std::runtime_error(what + ": '" + printable(text) + "' is not a comma-separated list of numbers");
    if (!std::isfinite(v))
      throw std::runtime_error(what + ": '" + printable(text) + "' is not a comma-separated list of finite numbers");
    vals.push_back(v);
  }
  if (expected >= 0 && static_cast<int>(vals.size()) != expected)
    throw std::runtime_error(what + ": expected " + std::to_string(expected) + " values, got " +
                             std::to_string(vals.size()));
  return Eigen::Map<Eigen::VectorXd>(vals.data(), static_cast<Eigen::Index>(vals.size()));
}

}  // namespace adp::cli
