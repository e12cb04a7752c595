#include "faults.hpp"

#include "random.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <memory>
#include <set>
#include <sstream>
#include <stdexcept>
#include <toml++/toml.h>

#include <CLI/CLI.hpp>
#include <fmt/core.h>

#include "adp/blob_reader.hpp"
#include "adp/controller.hpp"
#include "adp/fault.hpp"
#include "adp/sim/sil.hpp"
#include "artifacts.hpp"
#include "blob_io.hpp"
#include "shapes.hpp"

namespace adp::cli {

using nlohmann::json;

namespace {

// ------------------------------------------------------------ fault types

enum class Kind {
  SensorNaN,
  SensorInf,
  SensorBias,
  SensorNoise,
  SensorStuck,
  SensorDropout,
  ActuatorStuck,
  ActuatorGain,
  ActuatorDeadZone,
  ActuatorDrift,
  PlantDrift,
  ClockOverrun,
  BlobCorrupt,
  BlobTruncate,
};

struct TypeInfo {
  const char* name;
  Kind kind;
  const char* magnitude;
  std::uint32_t match;  // fault_bit() mask of the fault classes that count as detecting it
  int target_latency;   // ticks
};

constexpr std::uint32_t bit(FaultCode c) { return fault_bit(c); }
// A reading that disagrees with the plant: any sensor-side monitor, or the
// model residual (the reading is inconsistent with the last one and the
// command).
constexpr std::uint32_t kSensorClass = bit(FaultCode::OutOfEnvelope) | bit(FaultCode::SensorSpike) |
                                       bit(FaultCode::StuckSensor) | bit(FaultCode::ModelResidual);

const TypeInfo kTypes[] = {
    {"sensor_nan", Kind::SensorNaN, "unused: the reading is NaN", bit(FaultCode::NonFiniteState), 0},
    {"sensor_inf", Kind::SensorInf, "sign of the infinity read", bit(FaultCode::NonFiniteState), 0},
    {"sensor_bias", Kind::SensorBias, "offset added to the reading", kSensorClass, 1},
    {"sensor_noise", Kind::SensorNoise, "standard deviation of extra Gaussian noise", kSensorClass, 1},
    // Frozen at the true value, the reading is right until the plant moves:
    // the stuck window is the intended latency.
    {"sensor_stuck", Kind::SensorStuck, "unused: the reading freezes at its value at onset", kSensorClass, -1},
    {"sensor_dropout", Kind::SensorDropout, "the value read instead (e.g. 0)", kSensorClass, 1},
    {"actuator_stuck", Kind::ActuatorStuck, "the output u the actuator sticks at", bit(FaultCode::ModelResidual), 5},
    {"actuator_gain", Kind::ActuatorGain, "factor on the output u (gain loss < 1)", bit(FaultCode::ModelResidual), 5},
    {"actuator_dead_zone", Kind::ActuatorDeadZone, "extra dead-band width on each side, command units",
     bit(FaultCode::ModelResidual), 5},
    {"actuator_drift", Kind::ActuatorDrift, "slope change reached after `duration` ticks (then held)",
     bit(FaultCode::ModelResidual), 5},
    {"plant_drift", Kind::PlantDrift, "relative change of every plant coefficient", bit(FaultCode::ModelResidual), 5},
    {"clock_overrun", Kind::ClockOverrun, "extra clock counts spent in the onset tick",
     bit(FaultCode::DeadlineMiss), 1},
    {"blob_corrupt", Kind::BlobCorrupt, "byte offset of the flipped byte (CRC not resealed)",
     bit(FaultCode::BadParams), 0},
    {"blob_truncate", Kind::BlobTruncate, "bytes cut off the end", bit(FaultCode::BadParams), 0},
};

const TypeInfo& type_info(const std::string& name) {
  for (const auto& t : kTypes)
    if (name == t.name) return t;
  throw std::logic_error("unknown fault type " + name);
}

bool is_actuator(Kind k) { return k >= Kind::ActuatorStuck && k <= Kind::ActuatorDrift; }
bool is_blob(Kind k) { return k == Kind::BlobCorrupt || k == Kind::BlobTruncate; }

// ------------------------------------------------------------ schedule parsing

[[noreturn]] void fail(const std::string& where, const toml::node* node, const std::string& msg) {
  std::ostringstream os;
  os << where;
  if (node != nullptr && node->source().begin.line > 0) os << ":" << node->source().begin.line;
  os << ": " << msg;
  throw std::runtime_error(os.str());
}

void check_keys(const std::string& where, const toml::table& t, const std::string& prefix,
                const std::set<std::string>& allowed) {
  for (const auto& [k, v] : t)
    if (allowed.count(std::string(k.str())) == 0)
      fail(where, &v, "unknown key '" + prefix + std::string(k.str()) + "'");
}

double number(const std::string& where, const toml::node& n, const std::string& key) {
  auto v = n.value<double>();
  if (!v || !std::isfinite(*v)) fail(where, &n, "'" + key + "' must be a finite number");
  return *v;
}

long long integer(const std::string& where, const toml::node& n, const std::string& key, long long lo, long long hi) {
  auto v = n.value_exact<std::int64_t>();
  if (!v) fail(where, &n, "'" + key + "' must be an integer");
  if (*v < lo || *v > hi)
    fail(where, &n, "'" + key + "' = " + std::to_string(*v) + " is outside [" + std::to_string(lo) + ", " +
                        std::to_string(hi) + "]");
  return *v;
}

Eigen::VectorXd vec(const std::string& where, const toml::node& n, const std::string& key, int expected) {
  const toml::array* a = n.as_array();
  if (a == nullptr) fail(where, &n, "'" + key + "' must be an array of numbers");
  if (static_cast<int>(a->size()) != expected)
    fail(where, &n, "'" + key + "' has " + std::to_string(a->size()) + " entries, expected " + std::to_string(expected));
  Eigen::VectorXd v(expected);
  for (int i = 0; i < expected; ++i) v(i) = number(where, (*a)[static_cast<std::size_t>(i)], key);
  return v;
}

}  // namespace

std::vector<std::pair<std::string, std::string>> fault_types() {
  std::vector<std::pair<std::string, std::string>> out;
  for (const auto& t : kTypes) out.emplace_back(t.name, t.magnitude);
  return out;
}

Campaign parse_campaign(const std::string& text, const std::string& where, const Config& c) {
  toml::table root;
  try {
    root = toml::parse(text, where);
  } catch (const toml::parse_error& e) {
    std::ostringstream os;
    os << where << ":" << e.source().begin.line << ": " << e.description();
    throw std::runtime_error(os.str());
  }
  check_keys(where, root, "", {"campaign", "fault"});
  Campaign k;
  k.noise_sigma = Eigen::VectorXd::Zero(c.n);
  k.initial_states = {c.x0};
  k.onsets = {std::min(5, c.steps - 1)};
  if (const toml::node* cn = root.get("campaign")) {
    const toml::table* t = cn->as_table();
    if (t == nullptr) fail(where, cn, "'campaign' must be a table");
    check_keys(where, *t, "campaign.",
               {"steps", "seed", "noise_sigma", "initial_states", "onsets", "fault_free_runs", "window",
                "loop_tolerance"});
    if (auto* n = t->get("steps")) k.steps = static_cast<int>(integer(where, *n, "campaign.steps", 10, 10000000));
    if (auto* n = t->get("seed")) k.seed = static_cast<std::uint64_t>(integer(where, *n, "campaign.seed", 0, 1LL << 62));
    if (auto* n = t->get("noise_sigma")) {
      k.noise_sigma = vec(where, *n, "campaign.noise_sigma", c.n);
      if ((k.noise_sigma.array() < 0.0).any()) fail(where, n, "'campaign.noise_sigma' entries must be >= 0");
    }
    if (auto* n = t->get("initial_states")) {
      const toml::array* a = n->as_array();
      if (a == nullptr || a->empty()) fail(where, n, "'campaign.initial_states' must be a non-empty array of states");
      k.initial_states.clear();
      for (const auto& e : *a) {
        Eigen::VectorXd x = vec(where, e, "campaign.initial_states", c.n);
        if ((x.array() < c.fault_min.array()).any() || (x.array() > c.fault_max.array()).any())
          fail(where, &e, "an initial state lies outside the firmware envelope");
        k.initial_states.push_back(x);
      }
    }
    if (auto* n = t->get("fault_free_runs"))
      k.fault_free_runs = static_cast<int>(integer(where, *n, "campaign.fault_free_runs", 0, 100000));
    if (auto* n = t->get("window")) k.window = static_cast<int>(integer(where, *n, "campaign.window", 1, 100000));
    if (auto* n = t->get("loop_tolerance")) {
      k.loop_tolerance = number(where, *n, "campaign.loop_tolerance");
      if (!(k.loop_tolerance > 0.0)) fail(where, n, "'campaign.loop_tolerance' must be > 0");
    }
    if (auto* n = t->get("onsets")) {
      const toml::array* a = n->as_array();
      if (a == nullptr || a->empty()) fail(where, n, "'campaign.onsets' must be a non-empty array of ticks");
      k.onsets.clear();
      for (const auto& e : *a) {
        const long long o = integer(where, e, "campaign.onsets", std::numeric_limits<int>::min(),
                                    std::numeric_limits<int>::max());
        if (o < 0 || o >= k.steps)
          fail(where, &e, "onset " + std::to_string(o) + " is outside the run (0 .. " + std::to_string(k.steps - 1) +
                              ")");
        k.onsets.push_back(static_cast<int>(o));
      }
    }
  }
  for (int o : k.onsets)
    if (o >= k.steps) throw std::runtime_error(where + ": onset " + std::to_string(o) + " is outside the run");
  if (const toml::node* fn = root.get("fault")) {
    const toml::array* a = fn->as_array();
    if (a == nullptr) fail(where, fn, "'fault' must be an array of tables ([[fault]])");
    for (const auto& e : *a) {
      const toml::table* t = e.as_table();
      if (t == nullptr) fail(where, &e, "'fault' entries must be tables");
      check_keys(where, *t, "fault.", {"type", "channel", "magnitude", "duration"});
      FaultSpec f;
      const toml::node* tn = t->get("type");
      if (tn == nullptr) fail(where, &e, "a [[fault]] needs a 'type'");
      auto name = tn->value_exact<std::string>();
      if (!name) fail(where, tn, "'fault.type' must be a string");
      bool known = false;
      for (const auto& ti : kTypes) known = known || *name == ti.name;
      if (!known) {
        std::string list;
        for (const auto& ti : kTypes) list += (list.empty() ? "" : ", ") + std::string(ti.name);
        fail(where, tn, "unknown fault type '" + *name + "' (known: " + list + ")");
      }
      f.type = *name;
      const Kind kind = type_info(f.type).kind;
      const int channels = is_actuator(kind) ? c.m : c.n;
      if (auto* n = t->get("channel")) f.channel = static_cast<int>(integer(where, *n, "fault.channel", 0, channels - 1));
      if (auto* n = t->get("magnitude")) f.magnitude = number(where, *n, "fault.magnitude");
      if (auto* n = t->get("duration")) f.duration = static_cast<int>(integer(where, *n, "fault.duration", 0, k.steps));
      if (kind == Kind::ClockOverrun && !(f.magnitude >= 1.0 && f.magnitude < 4.0e9))
        fail(where, &e, "clock_overrun needs a magnitude (counts) in [1, 4e9)");
      if (kind == Kind::PlantDrift && !(f.magnitude > -1.0)) fail(where, &e, "plant_drift needs a magnitude > -1");
      if (kind == Kind::ActuatorDeadZone && !(f.magnitude >= 0.0))
        fail(where, &e, "actuator_dead_zone needs a magnitude >= 0");
      if (kind == Kind::SensorNoise && !(f.magnitude > 0.0)) fail(where, &e, "sensor_noise needs a magnitude > 0");
      if (is_blob(kind) && !(f.magnitude >= 0.0 && f.magnitude == std::floor(f.magnitude)))
        fail(where, &e, f.type + " needs a non-negative integer magnitude (bytes)");
      k.faults.push_back(f);
    }
  }
  if (k.faults.empty() && k.fault_free_runs == 0) throw std::runtime_error(where + ": the schedule has no runs");
  return k;
}

Campaign load_campaign(const std::string& path, const Config& c) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read schedule " + path);
  std::stringstream ss;
  ss << in.rdbuf();
  return parse_campaign(ss.str(), path, c);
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
  return parse_campaign(os.str(), "(built-in schedule)", c);
}

// ------------------------------------------------------------ running

namespace {

// The true plant, replaced by a drifted one from a given tick on.
class SwitchedPlant final : public sim::Plant {
 public:
  SwitchedPlant(const sim::Plant& nominal, const sim::Plant* drifted) : a_(nominal), b_(drifted) {}
  bool drifted = false;
  int n() const override { return a_.n(); }
  int m() const override { return a_.m(); }
  std::string name() const override { return a_.name(); }
  sim::Vec f(const sim::Vec& x) const override { return cur().f(x); }
  sim::Mat g(const sim::Vec& x) const override { return cur().g(x); }
  sim::Mat df_dx(const sim::Vec& x) const override { return cur().df_dx(x); }
  std::vector<sim::Mat> dg_dx(const sim::Vec& x) const override { return cur().dg_dx(x); }

 private:
  const sim::Plant& cur() const { return drifted && b_ != nullptr ? *b_ : a_; }
  const sim::Plant& a_;
  const sim::Plant* b_;
};

struct Injector {
  const TypeInfo* type = nullptr;  // nullptr: fault-free
  FaultSpec spec;
  std::uint32_t onset = 0, end = 0;  // active on [onset, end)
  std::vector<sim::DeadZone> dead_zones;
  Eigen::VectorXd sigma;
  Gauss noise{1};
  Gauss burst{2};
  float frozen = 0.0f;
  std::uint32_t clock_offset = 0;
  std::uint32_t clock_tick = ~0u;
  int clock_calls = 0;

  bool active(std::uint32_t k) const noexcept { return type != nullptr && k >= onset && k < end; }

  void sensor(std::uint32_t k, float* x) noexcept {
    for (Eigen::Index i = 0; i < sigma.size(); ++i)
      x[i] = static_cast<float>(static_cast<double>(x[i]) + sigma(i) * noise());
    const double b = burst();  // drawn every tick, so the stream does not depend on the fault
    if (!active(k)) return;
    float& xi = x[spec.channel];
    switch (type->kind) {
      case Kind::SensorNaN: xi = std::numeric_limits<float>::quiet_NaN(); break;
      case Kind::SensorInf: xi = (spec.magnitude < 0 ? -1.0f : 1.0f) * std::numeric_limits<float>::infinity(); break;
      case Kind::SensorBias: xi = static_cast<float>(static_cast<double>(xi) + spec.magnitude); break;
      case Kind::SensorNoise: xi = static_cast<float>(static_cast<double>(xi) + spec.magnitude * b); break;
      case Kind::SensorStuck:
        if (k == onset) frozen = xi;
        xi = frozen;
        break;
      case Kind::SensorDropout: xi = static_cast<float>(spec.magnitude); break;
      default: break;
    }
  }

  void actuator(std::uint32_t k, const float* v, double* u) noexcept {
    if (!active(k) || !is_actuator(type->kind)) return;
    const int j = spec.channel;
    const double vj = static_cast<double>(v[j]);
    switch (type->kind) {
      case Kind::ActuatorStuck: u[j] = spec.magnitude; break;
      case Kind::ActuatorGain: u[j] *= spec.magnitude; break;
      case Kind::ActuatorDeadZone: {
        const double w = spec.magnitude;
        const double shifted = vj > 0.0 ? std::max(0.0, vj - w) : std::min(0.0, vj + w);
        u[j] = dead_zones[static_cast<std::size_t>(j)].output(shifted);
        break;
      }
      case Kind::ActuatorDrift: {
        const double ramp = spec.duration > 0 ? std::min(1.0, (k - onset + 1.0) / spec.duration) : 1.0;
        u[j] *= 1.0 + spec.magnitude * ramp;
        break;
      }
      default: break;
    }
  }

  void clock(std::uint32_t k, std::uint32_t& counts) noexcept {
    if (k != clock_tick) {
      clock_tick = k;
      clock_calls = 0;
    }
    ++clock_calls;
    // The overrun happens inside the onset tick: its second reading is late.
    if (type != nullptr && type->kind == Kind::ClockOverrun && k >= onset && k < end && clock_calls == 2)
      clock_offset += static_cast<std::uint32_t>(spec.magnitude);
    counts += clock_offset;
  }
};

struct RunResult {
  std::vector<sim::Vec> x;           // true state per tick
  std::vector<std::uint32_t> raised; // monitors raised per tick
  std::vector<std::uint32_t> fault;  // latched fault per tick
  std::vector<double> residual_ratio;  // max_i |residual_i| / limit_i
  std::vector<double> bias_ratio;      // max_i |filtered residual_i| / bias limit_i
  std::vector<double> step_ratio;      // max_i |x_k - x_{k-1}| (as read) / spike limit
  long long out_of_bounds = 0, nonfinite = 0;
  bool refused = false;
  std::string refused_reason;
  int ticks = 0;
};

struct Limits {
  std::vector<double> command_min, command_max, neutral, residual, spike, bias;
};

template <class S>
RunResult run_one(const Config& c, const sim::Plant& nominal, const sim::Plant* drifted,
                  const std::vector<std::uint8_t>& blob, const Eigen::VectorXd& x0, int steps, Injector& inj,
                  const Limits& lim) {
  constexpr int n = S::n, m = S::m;
  SwitchedPlant plant(nominal, drifted);
  using Backend = sim::HostBackend<n, m, Injector>;
  Backend world(plant, c.dead_zone, x0, hal::ParamView{blob.data(), blob.size()}, inj, 1);
  world.reserve_records(static_cast<std::size_t>(steps));
  auto controller = std::make_unique<Controller<S, Backend>>(world);
  const hal::ParamView store = world.params();
  const blob::Status st = controller->init(store.data, store.size);
  RunResult r;
  r.refused = st != blob::Status::Ok;
  r.refused_reason = blob::status_name(st);
  r.x.reserve(static_cast<std::size_t>(steps));
  float prev_read[n] = {};
  for (int k = 0; k < steps; ++k) {
    if (inj.type != nullptr && inj.type->kind == Kind::PlantDrift) plant.drifted = inj.active(static_cast<std::uint32_t>(k));
    controller->tick();
    const auto& t = world.records().back();
    r.x.push_back(world.state());
    r.raised.push_back(t.raised);
    r.fault.push_back(t.fault);
    double rr = 0.0, sr = 0.0, br = 0.0;
    for (int i = 0; i < n; ++i) {
      rr = std::max(rr, std::abs(static_cast<double>(t.residual[i])) / lim.residual[static_cast<std::size_t>(i)]);
      br = std::max(br, std::abs(static_cast<double>(t.residual_filtered[i])) / lim.bias[static_cast<std::size_t>(i)]);
      const double d = static_cast<double>(t.x[i]) - static_cast<double>(prev_read[i]);
      if (k > 0 && std::isfinite(d)) sr = std::max(sr, std::abs(d) / lim.spike[static_cast<std::size_t>(i)]);
      prev_read[i] = t.x[i];
    }
    r.residual_ratio.push_back(rr);
    r.bias_ratio.push_back(br);
    r.step_ratio.push_back(sr);
    for (int j = 0; j < m; ++j) {
      const float v = world.command()[j];
      if (!std::isfinite(v)) ++r.nonfinite;
      // Disarmed, the only acceptable command is 0.
      const bool within = r.refused ? v == 0.0f
                                    : (static_cast<double>(v) >= lim.command_min[static_cast<std::size_t>(j)] &&
                                       static_cast<double>(v) <= lim.command_max[static_cast<std::size_t>(j)]);
      if (!within) ++r.out_of_bounds;
    }
    world.advance();
    ++r.ticks;
  }
  return r;
}

struct TypeStats {
  long long injected = 0, detected = 0, loop_changing = 0, loop_changing_detected = 0, within_target = 0;
  long long violations = 0;  // changed the closed loop within the target latency, not detected within it
  int max_latency = -1;
  json undetected = json::array();
  json late = json::array();
};

std::string fmt_num(double x) {
  std::ostringstream os;
  os.precision(3);
  os << x;
  return os.str();
}

}  // namespace

json run_campaign(const Config& c, const std::vector<std::uint8_t>& blob, const Campaign& k) {
  const blobio::Decoded dec = blobio::read(blob);
  if (dec.dims.n_states != c.n || dec.dims.m_inputs != c.m)
    throw std::runtime_error("parameter blob has " + dims_text(dec.dims) + ", the config's plant n=" +
                             std::to_string(c.n) + " m=" + std::to_string(c.m));
  const auto nominal = sim::make_plant(c.plant);
  json out;
  with_shape(dec.dims, [&](auto shape) {
    using S = decltype(shape);
    auto p = std::make_unique<Params<S>>();
    const blob::Status st = blob::load(blob.data(), blob.size(), *p);
    if (st != blob::Status::Ok)
      throw std::runtime_error(std::string("the firmware refuses the parameter blob: ") + blob::status_name(st));
    Limits lim;
    for (int j = 0; j < S::m; ++j) {
      lim.command_min.push_back(p->command_min[j]);
      lim.command_max.push_back(p->command_max[j]);
      lim.neutral.push_back(p->command_neutral[j]);
    }
    for (int i = 0; i < S::n; ++i) {
      lim.residual.push_back(p->residual_limit[i]);
      lim.spike.push_back(p->spike_limit[i]);
      lim.bias.push_back(p->bias_limit[i]);
    }
    const int clear = static_cast<int>(p->monitor_ticks[kFaultClear]);
    const int stuck_window = static_cast<int>(p->monitor_ticks[kStuckWindow]);

    long long runs = 0, ticks = 0, injected = 0, detected = 0, fp_ticks = 0, oob = 0, nonfinite = 0, crashes = 0;
    long long violations = 0;
    int max_latency = 0;
    json crash_list = json::array();
    std::map<std::string, TypeStats> stats;
    for (const auto& t : kTypes) stats[t.name];

    auto make_injector = [&](std::uint64_t stream) {
      Injector inj;
      inj.dead_zones = c.dead_zone;
      inj.sigma = k.noise_sigma;
      inj.noise = Gauss(k.seed * 0x100000001B3ull + 2 * stream + 1);
      inj.burst = Gauss(k.seed * 0x100000001B3ull + 2 * stream + 2);
      return inj;
    };
    auto tally = [&](const RunResult& r) {
      ++runs;
      ticks += r.ticks;
      oob += r.out_of_bounds;
      nonfinite += r.nonfinite;
    };

    // Fault-free runs, each with its own noise stream; stream s of initial
    // state i is also the reference for that state's faulty runs.
    std::vector<RunResult> reference;
    for (std::size_t i = 0; i < k.initial_states.size(); ++i) {
      for (int f = 0; f < std::max(1, k.fault_free_runs); ++f) {
        Injector inj = make_injector(i * 1000 + static_cast<std::uint64_t>(f));
        try {
          RunResult r = run_one<S>(c, *nominal, nullptr, blob, k.initial_states[i], k.steps, inj, lim);
          if (f < k.fault_free_runs) {
            tally(r);
            for (std::size_t t = 0; t < r.raised.size(); ++t) fp_ticks += (r.raised[t] != 0u || r.fault[t] != 0u);
          }
          if (f == 0) reference.push_back(std::move(r));
        } catch (const std::exception& e) {
          ++crashes;
          crash_list.push_back(std::string("fault-free run: ") + e.what());
          reference.emplace_back();
        }
      }
    }

    for (const FaultSpec& spec : k.faults) {
      const TypeInfo& ti = type_info(spec.type);
      TypeStats& ts = stats[spec.type];
      std::unique_ptr<sim::Plant> drifted;
      if (ti.kind == Kind::PlantDrift) drifted = sim::make_plant(c.plant, spec.magnitude);
      std::vector<std::uint8_t> bad = blob;
      if (ti.kind == Kind::BlobCorrupt) {
        const auto at = static_cast<std::size_t>(spec.magnitude) % bad.size();
        bad[at] = static_cast<std::uint8_t>(bad[at] ^ 0x5Au);
      }
      if (ti.kind == Kind::BlobTruncate) bad.resize(bad.size() - std::min(bad.size(), static_cast<std::size_t>(spec.magnitude)));
      // Blob faults are present from power-up: one onset, tick 0.
      const std::vector<int> onsets = is_blob(ti.kind) ? std::vector<int>{0} : k.onsets;
      const int target = ti.target_latency >= 0 ? ti.target_latency : stuck_window;
      for (std::size_t i = 0; i < k.initial_states.size(); ++i) {
        for (int onset : onsets) {
          Injector inj = make_injector(i * 1000);
          inj.type = &ti;
          inj.spec = spec;
          inj.onset = static_cast<std::uint32_t>(onset);
          const bool ramps = ti.kind == Kind::ActuatorDrift;
          inj.end = spec.duration == 0 || ramps ? static_cast<std::uint32_t>(k.steps)
                                                : static_cast<std::uint32_t>(onset + spec.duration);
          ++injected;
          ++ts.injected;
          RunResult r;
          try {
            r = run_one<S>(c, *nominal, drifted.get(), bad, k.initial_states[i], k.steps, inj, lim);
          } catch (const std::exception& e) {
            ++crashes;
            crash_list.push_back(spec.type + ": " + e.what());
            continue;
          }
          tally(r);
          // Detection: the first tick at or after onset, inside the window,
          // on which a matching monitor fired.
          int latency = -1;
          const int last = std::min(k.steps - 1, onset + k.window);
          for (int t = onset; t <= last && latency < 0; ++t)
            if ((r.raised[static_cast<std::size_t>(t)] & ti.match) != 0u) latency = t - onset;
          // Effect on the closed loop before detection (or over the window).
          const RunResult& ref = reference[i];
          double effect = 0.0;
          const int effect_end = latency >= 0 ? onset + latency : last;
          if (!ref.x.empty())
            for (int t = onset; t <= effect_end && t < k.steps; ++t) {
              const double d = (r.x[static_cast<std::size_t>(t)] - ref.x[static_cast<std::size_t>(t)]).cwiseAbs().maxCoeff();
              effect = std::isfinite(d) ? std::max(effect, d) : std::numeric_limits<double>::infinity();
            }
          // The same, up to the target latency: a fault that moved the loop
          // by then must have been detected by then.
          double effect_target = 0.0;
          if (!ref.x.empty())
            for (int t = onset; t <= std::min(onset + target, effect_end) && t < k.steps; ++t) {
              const double d = (r.x[static_cast<std::size_t>(t)] - ref.x[static_cast<std::size_t>(t)]).cwiseAbs().maxCoeff();
              effect_target = std::isfinite(d) ? std::max(effect_target, d) : std::numeric_limits<double>::infinity();
            }
          double rmax = 0.0, smax = 0.0, bmax = 0.0;
          for (int t = onset; t <= last; ++t) {
            rmax = std::max(rmax, r.residual_ratio[static_cast<std::size_t>(t)]);
            bmax = std::max(bmax, r.bias_ratio[static_cast<std::size_t>(t)]);
            smax = std::max(smax, r.step_ratio[static_cast<std::size_t>(t)]);
          }
          // Unusable readings, a late tick and a bad blob always count.
          const bool changes = is_blob(ti.kind) || ti.kind == Kind::ClockOverrun || ti.kind == Kind::SensorNaN ||
                               ti.kind == Kind::SensorInf || effect > k.loop_tolerance;
          // Blob faults: the controller must refuse and stay neutral.
          if (is_blob(ti.kind) && !r.refused) latency = -1;
          if (changes) ++ts.loop_changing;
          const bool always = is_blob(ti.kind) || ti.kind == Kind::ClockOverrun || ti.kind == Kind::SensorNaN ||
                              ti.kind == Kind::SensorInf;
          const bool in_time = latency >= 0 && latency <= target;
          if ((always || effect_target > k.loop_tolerance) && !in_time) {
            ++ts.violations;
            ++violations;
          }
          if (latency >= 0) {
            ++detected;
            ++ts.detected;
            if (changes) ++ts.loop_changing_detected;
            if (latency <= target) ++ts.within_target;
            else
              ts.late.push_back({{"x0", std::vector<double>(k.initial_states[i].data(), k.initial_states[i].data() + c.n)},
                                 {"onset", onset}, {"latency_ticks", latency},
                                 {"deviation_at_target_latency", effect_target},
                                 {"reason", effect_target > k.loop_tolerance
                                                ? std::string("late: the closed loop had already moved")
                                                : "small at onset: the true state stayed within " +
                                                      fmt_num(k.loop_tolerance) + " of the fault-free run for " +
                                                      std::to_string(target) + " ticks (max " +
                                                      fmt_num(effect_target) + ")"}});
            ts.max_latency = std::max(ts.max_latency, latency);
            max_latency = std::max(max_latency, latency);
          } else {
            std::string why;
            if (is_blob(ti.kind)) why = "the controller accepted the damaged blob";
            else if (!changes)
              why = "no effect on the closed loop: the true state stays within " + fmt_num(k.loop_tolerance) +
                    " of the fault-free run (max " + fmt_num(effect) + ")";
            else
              why = "below the monitors' thresholds: largest one-tick step " + fmt_num(smax) +
                    " x spike limit, largest residual " + fmt_num(rmax) + " x residual limit (needs " +
                    std::to_string(static_cast<int>(p->monitor_ticks[kResidualPersist])) +
                    " ticks in a row), largest filtered residual " + fmt_num(bmax) +
                    " x its limit; closed-loop deviation " + fmt_num(effect);
            ts.undetected.push_back({{"x0", std::vector<double>(k.initial_states[i].data(), k.initial_states[i].data() + c.n)},
                                     {"onset", onset}, {"channel", spec.channel}, {"magnitude", spec.magnitude},
                                     {"changes_closed_loop", changes}, {"reason", why}});
          }
        }
      }
    }

    json per = json::object();
    for (const auto& t : kTypes) {
      const TypeStats& s = stats[t.name];
      if (s.injected == 0) continue;
      per[t.name] = {{"injected", s.injected},
                     {"detected", s.detected},
                     {"changes_closed_loop", s.loop_changing},
                     {"changes_closed_loop_detected", s.loop_changing_detected},
                     {"max_detection_latency_ticks", s.max_latency < 0 ? json(nullptr) : json(s.max_latency)},
                     {"target_latency_ticks", t.target_latency >= 0 ? t.target_latency : stuck_window},
                     {"detected_within_target", s.within_target},
                     {"target_violations", s.violations},
                     {"magnitude", t.magnitude},
                     {"undetected", s.undetected},
                     {"late", s.late}};
    }
    out = {{"runs", runs},
           {"faults_injected", injected},
           {"faults_detected", detected},
           {"max_detection_latency_ticks", max_latency},
           {"false_positive_ticks", fp_ticks},
           {"command_out_of_bounds", oob},
           {"nonfinite_commands", nonfinite},
           {"crashes", crashes},
           {"crash_messages", crash_list},
           {"target_violations", violations},
           {"ticks", ticks},
           {"fault_free_runs", k.fault_free_runs * static_cast<long long>(k.initial_states.size())},
           {"steps_per_run", k.steps},
           {"noise_sigma", std::vector<double>(k.noise_sigma.data(), k.noise_sigma.data() + c.n)},
           {"residual_limit", lim.residual},
           {"spike_limit", lim.spike},
           {"bias_limit", lim.bias},
           {"fault_clear_ticks", clear},
           {"stuck_window_ticks", stuck_window},
           {"window_ticks", k.window},
           {"loop_tolerance", k.loop_tolerance},
           {"per_fault", per}};
  });
  return out;
}

void register_faults_verb(CLI::App& app) {
  struct Args {
    std::string config, params, schedule, json_out;
  };
  auto a = std::make_shared<Args>();
  CLI::App* s = app.add_subcommand("faults", "Fault-injection campaign: the firmware against injected faults, in lockstep");
  s->add_option("--config", a->config, "Scenario config (TOML)")->required();
  s->add_option("--params", a->params, "Parameter blob")->required()->check(CLI::ExistingFile);
  s->add_option("--schedule", a->schedule, "Fault schedule (TOML, see tools/cli/faults.hpp; default: built in)")
      ->check(CLI::ExistingFile);
  s->add_option("--json", a->json_out, "Campaign summary JSON to write");
  s->callback([a] {
    const Config c = load_config(a->config);
    const auto bytes = blobio::read_file(a->params);
    const Campaign k = a->schedule.empty() ? default_campaign(c) : load_campaign(a->schedule, c);
    const json out = run_campaign(c, bytes, k);
    if (!a->json_out.empty()) write_json(a->json_out, out);
    fmt::print("faults: {} runs, {} ticks: {} of {} faults detected (max latency {} ticks), {} false-positive ticks, "
               "{} commands out of bounds, {} non-finite, {} crashes, {} missed targets\n",
               out["runs"].get<long long>(), out["ticks"].get<long long>(), out["faults_detected"].get<long long>(),
               out["faults_injected"].get<long long>(), out["max_detection_latency_ticks"].get<int>(),
               out["false_positive_ticks"].get<long long>(), out["command_out_of_bounds"].get<long long>(),
               out["nonfinite_commands"].get<long long>(), out["crashes"].get<long long>(),
               out["target_violations"].get<long long>());
  });
}

}  // namespace adp::cli
