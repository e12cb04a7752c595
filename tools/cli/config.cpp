#include "config.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <set>
#include <sstream>
#include <stdexcept>
#include <toml++/toml.h>

namespace adp::cli {

namespace {

[[noreturn]] void fail(const std::string& file, const toml::node* node, const std::string& msg) {
  std::ostringstream os;
  os << file;
  if (node != nullptr && node->source().begin.line > 0) os << ":" << node->source().begin.line;
  os << ": " << msg;
  throw std::runtime_error(os.str());
}

// A table whose keys must all be consumed: anything left over is unknown.
class Table {
 public:
  Table(const std::string& file, const toml::table& t, std::string where)
      : file_(file), t_(t), where_(std::move(where)) {}

  const toml::node* find(const std::string& key) {
    used_.insert(key);
    return t_.get(key);
  }
  const toml::node* need(const std::string& key) {
    const toml::node* n = find(key);
    if (n == nullptr) fail(file_, &t_, "missing key '" + qualified(key) + "'");
    return n;
  }
  std::string qualified(const std::string& key) const { return where_.empty() ? key : where_ + "." + key; }

  double number(const std::string& key, const toml::node* n) const {
    if (auto v = n->value<double>()) return *v;
    fail(file_, n, "'" + qualified(key) + "' must be a number");
  }
  double get_number(const std::string& key, double fallback) {
    const toml::node* n = find(key);
    return n == nullptr ? fallback : number(key, n);
  }
  double need_number(const std::string& key) { return number(key, need(key)); }
  int get_int(const std::string& key, int fallback, int lo, int hi) {
    const toml::node* n = find(key);
    if (n == nullptr) return fallback;
    auto v = n->value_exact<std::int64_t>();
    if (!v) fail(file_, n, "'" + qualified(key) + "' must be an integer");
    if (*v < lo || *v > hi)
      fail(file_, n, "'" + qualified(key) + "' = " + std::to_string(*v) + " is outside [" + std::to_string(lo) +
                         ", " + std::to_string(hi) + "]");
    return static_cast<int>(*v);
  }
  bool get_bool(const std::string& key, bool fallback) {
    const toml::node* n = find(key);
    if (n == nullptr) return fallback;
    auto v = n->value_exact<bool>();
    if (!v) fail(file_, n, "'" + qualified(key) + "' must be true or false");
    return *v;
  }
  std::string get_string(const std::string& key, const std::string& fallback, const std::set<std::string>& allowed) {
    const toml::node* n = find(key);
    return n == nullptr ? fallback : string(key, n, allowed);
  }
  // An array of strings, each one of `allowed` (any if empty), no repeats.
  std::vector<std::string> get_strings(const std::string& key, const std::set<std::string>& allowed) {
    const toml::node* n = find(key);
    if (n == nullptr) return {};
    const toml::array* a = n->as_array();
    if (a == nullptr) fail(file_, n, "'" + qualified(key) + "' must be an array of strings");
    std::vector<std::string> out;
    for (const auto& e : *a) {
      std::string s = string(key, &e, allowed);
      if (std::find(out.begin(), out.end(), s) != out.end())
        fail(file_, &e, "'" + qualified(key) + "' lists '" + s + "' twice");
      out.push_back(std::move(s));
    }
    return out;
  }
  std::string string(const std::string& key, const toml::node* n, const std::set<std::string>& allowed) const {
    auto v = n->value_exact<std::string>();
    if (!v) fail(file_, n, "'" + qualified(key) + "' must be a string");
    if (!allowed.empty() && allowed.count(*v) == 0) {
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
      fail(file_, n, "'" + qualified(key) + "' = '" + *v + "' is not one of: " + list);
    }
    return *v;
  }
  Eigen::VectorXd vector(const std::string& key, const toml::node* n, int expected) const {
    const toml::array* a = n->as_array();
    if (a == nullptr) fail(file_, n, "'" + qualified(key) + "' must be an array of numbers");
    if (expected >= 0 && static_cast<int>(a->size()) != expected)
      fail(file_, n, "'" + qualified(key) + "' has " + std::to_string(a->size()) + " entries, expected " +
                         std::to_string(expected));
    Eigen::VectorXd v(static_cast<Eigen::Index>(a->size()));
    for (std::size_t i = 0; i < a->size(); ++i) {
      auto x = (*a)[i].value<double>();
      if (!x || !std::isfinite(*x)) fail(file_, &(*a)[i], "'" + qualified(key) + "' entries must be finite numbers");
      v(static_cast<Eigen::Index>(i)) = *x;
    }
    return v;
  }
  Eigen::VectorXd need_vector(const std::string& key, int expected) { return vector(key, need(key), expected); }
  // A number for every entry, or an array of `count` numbers; each >= 0.
  Eigen::VectorXd get_nonnegative(const std::string& key, int count) {
    const toml::node* n = find(key);
    Eigen::VectorXd v = Eigen::VectorXd::Zero(count);
    if (n == nullptr) return v;
    if (n->as_array() != nullptr)
      v = vector(key, n, count);
    else
      v.setConstant(number(key, n));
    if (!v.allFinite() || (v.array() < 0).any())
      fail(file_, n, "'" + qualified(key) + "' must be >= 0 (a number, or an array of " + std::to_string(count) + ")");
    return v;
  }
  Eigen::MatrixXd need_matrix(const std::string& key, int rows, int cols) {
    const toml::node* n = need(key);
    const toml::array* a = n->as_array();
    if (a == nullptr || static_cast<int>(a->size()) != rows)
      fail(file_, n, "'" + qualified(key) + "' must be a " + std::to_string(rows) + "x" + std::to_string(cols) +
                         " array of arrays");
    Eigen::MatrixXd M(rows, cols);
    for (int r = 0; r < rows; ++r) M.row(r) = vector(key, &(*a)[static_cast<std::size_t>(r)], cols).transpose();
    return M;
  }
  Table sub(const std::string& key, bool required) {
    const toml::node* n = required ? need(key) : find(key);
    static const toml::table empty;
    if (n == nullptr) return Table(file_, empty, qualified(key));
    const toml::table* t = n->as_table();
    if (t == nullptr) fail(file_, n, "'" + qualified(key) + "' must be a table");
    return Table(file_, *t, qualified(key));
  }
  void finish() const {
    for (const auto& [k, v] : t_)
      if (used_.count(std::string(k.str())) == 0) fail(file_, &v, "unknown key '" + qualified(std::string(k.str())) + "'");
  }
  const std::string& file() const { return file_; }
  const toml::table& raw() const { return t_; }

 private:
  std::string file_;
  const toml::table& t_;
  std::string where_;
  std::set<std::string> used_;
};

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
  k.samples = t.get_int("samples", k.samples, 50, 10000000);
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
  k.sensor_noise = t.get_nonnegative("sensor_noise", n);
  k.sensor_resolution = t.get_nonnegative("sensor_resolution", n);
  k.output_noise = t.get_nonnegative("output_noise", m);
  k.output_resolution = t.get_nonnegative("output_resolution", m);
  k.layout = t.get_string("layout", k.layout, {"transitions", "per_tick"});
  t.finish();
  if (k.mode == "closed_loop") {
    if (k.controller == "linear" && k.feedback.size() == 0)
      fail(file, nullptr, "collect.mode = \"closed_loop\" with controller = \"linear\" needs 'collect.feedback' (" +
                             std::to_string(m) + "x" + std::to_string(n) + ", v = -feedback x)");
    if (k.controller == "blob" && k.params.empty())
      fail(file, nullptr, "collect.mode = \"closed_loop\" with controller = \"blob\" needs 'collect.params'");
  }
  return k;
}

}  // namespace

void require_simulator(const Config& c, const std::string& verb) {
  if (!c.has_simulator())
    throw std::runtime_error(verb + " needs the config's simulator ([plant] model); " + c.path + " names none");
}

Config load_config(const std::string& path, const std::string& collect_file) {
  if (!std::filesystem::is_regular_file(path)) throw std::runtime_error(path + ": no such config file");
  toml::table root;
  try {
    root = toml::parse_file(path);
  } catch (const toml::parse_error& e) {
    std::ostringstream os;
    os << path << ":" << e.source().begin.line << ": malformed TOML: " << e.description();
    throw std::runtime_error(os.str());
  }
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
        fail(path, nullptr, "[plant] needs 'model' (a simulator) or 'states' and 'inputs' (the dimensions of a plant "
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
    if (!c.R.isDiagonal())
      fail(path, t.find("R"), "'cost.R' must be diagonal: W(u) is tabulated per input channel");
    c.n_star = t.get_int("n_star", 1000, 10, 1000000);
    t.finish();
  }
  {
    Table t = top.sub("actuator", true);
    c.command_min = t.need_vector("command_min", m);
    c.command_max = t.need_vector("command_max", m);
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
      if (!(c.command_min(j) < c.command_max(j)))
        fail(path, t.find("command_min"), "command_min must be below command_max on channel " + std::to_string(j));
      if (!c.has_simulator()) continue;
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
    if (!(d.confidence >= 0.5 && d.confidence < 1)) fail(path, t.find("confidence"), "'identify.confidence' must be in [0.5, 1)");
    d.holdout = t.get_number("holdout", d.holdout);
    if (!(d.holdout > 0.0 && d.holdout < 0.9)) fail(path, t.find("holdout"), "'identify.holdout' must be in (0, 0.9)");
    d.holdout_block = t.get_int("holdout_block", d.holdout_block, 0, 100000000);
    d.max_bad_rows = t.get_number("max_bad_rows", d.max_bad_rows);
    if (!(d.max_bad_rows >= 0 && d.max_bad_rows < 0.5))
      fail(path, t.find("max_bad_rows"), "'identify.max_bad_rows' must be in [0, 0.5)");
    d.coverage_cells = t.get_int("coverage_cells", d.coverage_cells, 0, 1000);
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
  if (!collect_file.empty()) {
    if (!std::filesystem::is_regular_file(collect_file)) throw std::runtime_error(collect_file + ": no such log-kind file");
    toml::table lroot;
    try {
      lroot = toml::parse_file(collect_file);
    } catch (const toml::parse_error& e) {
      std::ostringstream os;
      os << collect_file << ":" << e.source().begin.line << ": malformed TOML: " << e.description();
      throw std::runtime_error(os.str());
    }
    Table lt(collect_file, lroot, "");
    Table t = lt.sub("collect", true);
    c.collect = read_collect(t, c.n, c.m, collect_file);
    lt.finish();
  }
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
