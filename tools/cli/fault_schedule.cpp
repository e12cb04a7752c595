#include "fault_schedule.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "fault_types.hpp"
#include "toml_read.hpp"

namespace adp::cli {

namespace {

using faults::Kind;
using faults::kTypes;
using toml_read::fail;
using toml_read::Table;

Campaign read_campaign(const toml::table& root, const std::string& where, const Config& c) {
  Campaign k;
  k.noise_sigma = Eigen::VectorXd::Zero(c.n);
  k.initial_states = {c.x0};
  k.onsets = {std::min(5, c.steps - 1)};
  Table top(where, root, "");
  Table t = top.sub("campaign", false);
  const toml::node* fault_list = top.find("fault");
  top.finish();

  k.steps = t.get_int("steps", k.steps, 10, 10000000);
  k.seed = static_cast<std::uint64_t>(t.get_integer("seed", static_cast<long long>(k.seed), 0, 1LL << 62));
  if (const toml::node* n = t.find("noise_sigma")) {
    k.noise_sigma = t.vector("noise_sigma", n, c.n);
    if ((k.noise_sigma.array() < 0.0).any()) fail(where, n, "'campaign.noise_sigma' entries must be >= 0");
  }
  if (const toml::node* n = t.find("initial_states")) {
    const toml::array* a = n->as_array();
    if (a == nullptr || a->empty()) fail(where, n, "'campaign.initial_states' must be a non-empty array of states");
    k.initial_states.clear();
    for (const auto& e : *a) {
      Eigen::VectorXd x = t.vector("initial_states", &e, c.n);
      if ((x.array() < c.fault_min.array()).any() || (x.array() > c.fault_max.array()).any())
        fail(where, &e, "an initial state lies outside the firmware envelope");
      k.initial_states.push_back(x);
    }
  }
  k.fault_free_runs = t.get_int("fault_free_runs", k.fault_free_runs, 0, 100000);
  k.window = t.get_int("window", k.window, 1, 100000);
  if (const toml::node* n = t.find("loop_tolerance")) {
    k.loop_tolerance = t.number("loop_tolerance", n);
    if (!(k.loop_tolerance > 0.0)) fail(where, n, "'campaign.loop_tolerance' must be > 0");
  }
  if (const toml::node* n = t.find("onsets")) {
    const toml::array* a = n->as_array();
    if (a == nullptr || a->empty()) fail(where, n, "'campaign.onsets' must be a non-empty array of ticks");
    k.onsets.clear();
    for (const auto& e : *a) {
      const long long o = t.integer("onsets", &e, std::numeric_limits<int>::min(), std::numeric_limits<int>::max());
      if (o < 0 || o >= k.steps)
        fail(where, &e,
             "onset " + std::to_string(o) + " is outside the run (0 .. " + std::to_string(k.steps - 1) + ")");
      k.onsets.push_back(static_cast<int>(o));
    }
  }
  t.finish();
  for (int o : k.onsets)
    if (o >= k.steps) throw std::runtime_error(where + ": onset " + std::to_string(o) + " is outside the run");

  if (fault_list != nullptr) {
    const toml::array* a = fault_list->as_array();
    if (a == nullptr) fail(where, fault_list, "'fault' must be an array of tables ([[fault]])");
    for (const auto& e : *a) {
      const toml::table* entry = e.as_table();
      if (entry == nullptr) fail(where, &e, "'fault' entries must be tables");
      Table ft(where, *entry, "fault");
      const toml::node* type = ft.find("type");
      const toml::node* channel = ft.find("channel");
      const toml::node* magnitude = ft.find("magnitude");
      const toml::node* duration = ft.find("duration");
      ft.finish();
      if (type == nullptr) fail(where, &e, "a [[fault]] needs a 'type'");
      FaultSpec f;
      f.type = ft.string("type", type, {});
      const faults::TypeInfo* info = faults::find_type(f.type);
      if (info == nullptr) {
        std::string list;
        for (const auto& ti : kTypes) list += (list.empty() ? "" : ", ") + std::string(ti.name);
        fail(where, type, "unknown fault type '" + f.type + "' (known: " + list + ")");
      }
      const Kind kind = info->kind;
      const int channels = faults::is_actuator(kind) ? c.m : c.n;
      if (channel != nullptr) f.channel = static_cast<int>(ft.integer("channel", channel, 0, channels - 1));
      if (magnitude != nullptr) f.magnitude = ft.number("magnitude", magnitude);
      if (duration != nullptr) f.duration = static_cast<int>(ft.integer("duration", duration, 0, k.steps));
      if (kind == Kind::ClockOverrun && !(f.magnitude >= 1.0 && f.magnitude < 4.0e9))
        fail(where, &e, "clock_overrun needs a magnitude (counts) in [1, 4e9)");
      if (kind == Kind::PlantDrift && !(f.magnitude > -1.0)) fail(where, &e, "plant_drift needs a magnitude > -1");
      if (kind == Kind::ActuatorDeadZone && !(f.magnitude >= 0.0))
        fail(where, &e, "actuator_dead_zone needs a magnitude >= 0");
      if (kind == Kind::SensorNoise && !(f.magnitude > 0.0)) fail(where, &e, "sensor_noise needs a magnitude > 0");
      // A byte offset may be 0; a cut of 0 bytes would damage nothing.
      const double least = kind == Kind::BlobTruncate ? 1.0 : 0.0;
      if (faults::is_blob(kind) &&
          !(f.magnitude >= least && f.magnitude <= 1.0e9 && f.magnitude == std::floor(f.magnitude)))
        fail(where, &e, f.type + " needs an integer magnitude (bytes) in [" + (least > 0 ? "1" : "0") + ", 1e9]");
      k.faults.push_back(f);
    }
  }
  if (k.faults.empty() && k.fault_free_runs == 0) throw std::runtime_error(where + ": the schedule has no runs");
  return k;
}

}  // namespace

std::vector<std::pair<std::string, std::string>> fault_types() {
  std::vector<std::pair<std::string, std::string>> out;
  for (const auto& t : kTypes) out.emplace_back(t.name, t.magnitude);
  return out;
}

Campaign parse_campaign(const std::string& text, const std::string& where, const Config& c) {
  return read_campaign(toml_read::parse(text, where), where, c);
}

Campaign load_campaign(const std::string& path, const Config& c) {
  return read_campaign(toml_read::parse_file(path, "schedule"), path, c);
}

Campaign default_campaign(const Config& c) {
  // Initial states spread over the training envelope, onsets in the
  // transient and after it has settled.
  std::ostringstream os;
  os.precision(17);
  auto arr = [&](const Eigen::VectorXd& v) {
    os << "[";
    for (Eigen::Index i = 0; i < v.size(); ++i) os << (i ? ", " : "") << v(i);
    os << "]";
  };
  os << "[campaign]\nsteps = 5000\nseed = " << c.seed << "\nnoise_sigma = ";
  const Eigen::VectorXd span = c.train_max - c.train_min;
  // Realistic sensor noise: 1e-4 of the training span per state.
  arr(Eigen::VectorXd(1.0e-4 * span));
  os << "\ninitial_states = [";
  const double f[4][2] = {{0.5, -0.5}, {-0.75, 0.5}, {0.25, 0.75}, {-0.4, -0.6}};
  for (int s = 0; s < 4; ++s) {
    Eigen::VectorXd x(c.n);
    for (int i = 0; i < c.n; ++i) x(i) = 0.5 * (c.train_min(i) + c.train_max(i)) + f[s][i % 2] * 0.5 * span(i);
    os << (s ? ", " : "");
    arr(x);
  }
  os << "]\nonsets = [5, 30, 150]\nfault_free_runs = 10\nwindow = 50\nloop_tolerance = 0.01\n";
  auto fault = [&](const char* type, int channel, double magnitude, int duration) {
    os << "\n[[fault]]\ntype = \"" << type << "\"\nchannel = " << channel << "\nmagnitude = " << magnitude
       << "\nduration = " << duration << "\n";
  };
  const int last = c.n - 1;
  fault("sensor_nan", 0, 0.0, 1);
  fault("sensor_inf", last, -1.0, 3);
  fault("sensor_bias", 0, 0.5, 0);
  fault("sensor_bias", last, 0.02, 0);
  fault("sensor_noise", last, 0.3, 20);
  fault("sensor_stuck", 0, 0.0, 0);
  fault("sensor_dropout", last, 0.0, 0);
  fault("actuator_stuck", 0, 0.5 * c.command_max(0), 0);
  fault("actuator_gain", 0, 0.3, 0);
  fault("actuator_dead_zone", 0, 0.3, 0);
  fault("actuator_drift", 0, -0.6, 20);
  fault("plant_drift", 0, 0.3, 0);
  fault("clock_overrun", 0, 2.0 * c.tick_budget, 1);
  fault("blob_corrupt", 0, 200.0, 0);
  fault("blob_truncate", 0, 4.0, 0);
  if (c.adapt) {
    // The adaptive controller: actuator changes inside its ranges too, which
    // it should adapt to rather than hold (a weaker gain, a band wider by a
    // quarter of the narrower breakpoint, a gain that ramps up by 20%).
    const sim::DeadZone& z = c.dead_zone[0];
    fault("actuator_gain", 0, 0.8, 0);
    fault("actuator_dead_zone", 0, 0.25 * std::min(-z.b_l, z.b_r), 0);
    fault("actuator_drift", 0, 0.2, 200);
  }
  return parse_campaign(os.str(), "(built-in schedule)", c);
}

}  // namespace adp::cli
