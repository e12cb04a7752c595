#include "config.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <set>
#include <sstream>
#include <stdexcept>

#include "toml_read.hpp"

namespace adp::cli {

namespace {

using toml_read::fail;
using toml_read::Table;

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

}  // namespace

Config load_config(const std::string& path) {
  if (!std::filesystem::is_regular_file(path)) throw std::runtime_error(path + ": no such config file");
  const toml::table root = toml_read::parse_file(path, "config");
  Config c;
  c.path = path;
  Table top(path, root, "");
  c.name = top.get_string("name", std::filesystem::path(path).stem().string(), {});
  if (c.name.empty() || c.name.find_first_of("/\\ ") != std::string::npos)
    fail(path, top.find("name"), "'name' must be a non-empty word without slashes or spaces");
  c.seed = static_cast<std::uint64_t>(top.get_int("seed", 1, 0, 2147483647));

  {
    Table t = top.sub("plant", true);
    std::set<std::string> names;
    for (const auto& nm : sim::plant_names()) names.insert(nm);
    c.plant = t.get_string("model", "", names);
    if (c.plant.empty()) fail(path, t.need("model"), "missing key 'plant.model'");
    t.finish();
    auto p = sim::make_plant(c.plant);
    c.n = p->n();
    c.m = p->m();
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
    if (!c.R.isDiagonal())
      fail(path, t.find("R"), "'cost.R' must be diagonal: W(u) is tabulated per input channel");
    c.n_star = t.get_int("n_star", 1000, 10, 1000000);
    t.finish();
  }
  {
    Table t = top.sub("actuator", true);
    c.command_min = t.need_vector("command_min", m);
    c.command_max = t.need_vector("command_max", m);
    const toml::node* dz = t.need("dead_zone");
    const toml::array* a = dz->as_array();
    if (a == nullptr || static_cast<int>(a->size()) != m)
      fail(path, dz, "'actuator.dead_zone' must be an array of " + std::to_string(m) + " tables");
    for (std::size_t j = 0; j < a->size(); ++j)
      c.dead_zone.push_back(read_dead_zone(path, (*a)[j], "actuator.dead_zone[" + std::to_string(j) + "]"));
    t.finish();
    for (int j = 0; j < m; ++j) {
      const auto& z = c.dead_zone[static_cast<std::size_t>(j)];
      if (!(c.command_min(j) < z.b_l && z.b_r < c.command_max(j)))
        fail(path, t.find("command_min"), "command limits must lie outside the dead band of channel " + std::to_string(j));
      if (!z.monotone_on(c.command_min(j), c.command_max(j)))
        fail(path, dz, "dead-zone of channel " + std::to_string(j) + " is not monotone on the command limits");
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
      if (!(c.train_min(i) < c.train_max(i))) fail(path, t.find("train_min"), "training envelope is empty");
      if (!(c.fault_min(i) <= c.train_min(i) && c.train_max(i) <= c.fault_max(i)))
        fail(path, t.find("fault_min"), "the fault envelope must contain the training envelope");
    }
  }
  {
    Table t = top.sub("collect", false);
    c.collect_samples = t.get_int("samples", c.collect_samples, 50, 10000000);
    c.collect_holdout = t.get_number("holdout", c.collect_holdout);
    if (!(c.collect_holdout > 0.0 && c.collect_holdout < 0.9)) fail(path, t.find("holdout"), "'collect.holdout' must be in (0, 0.9)");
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
    t.finish();
    for (double lr : {c.critic_learning_rate, c.action_learning_rate})
      if (!(lr > 0.0 && lr < 10.0)) fail(path, nullptr, "learning rates must be in (0, 10)");
  }
  {
    Table t = top.sub("run", true);
    c.x0 = t.need_vector("x0", n);
    c.steps = t.get_int("steps", c.steps, 1, 10000000);
    c.grid = t.get_int("grid", c.grid, 1, 101);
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
    c.report_only = t.get_strings("report_only", {"model_residual", "deadline_miss"});
    t.finish();
  }
  top.finish();
  return c;
}

Eigen::VectorXd parse_vector(const std::string& text, int expected, const std::string& what) {
  std::vector<double> vals;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    std::size_t used = 0;
    double v = 0.0;
    try {
      v = std::stod(item, &used);
    } catch (const std::exception&) {
      throw std::runtime_error(what + ": '" + text + "' is not a comma-separated list of numbers");
    }
    if (used != item.size() || !std::isfinite(v))
      throw std::runtime_error(what + ": '" + text + "' is not a comma-separated list of finite numbers");
    vals.push_back(v);
  }
  if (expected >= 0 && static_cast<int>(vals.size()) != expected)
    throw std::runtime_error(what + ": expected " + std::to_string(expected) + " values, got " +
                             std::to_string(vals.size()));
  return Eigen::Map<Eigen::VectorXd>(vals.data(), static_cast<Eigen::Index>(vals.size()));
}

}  // namespace adp::cli
