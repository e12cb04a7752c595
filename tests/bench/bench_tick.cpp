// Host benchmark: ns per control tick and per network for adp::PaperShape,
// against a plain baseline in the same run (the same networks and steps
// written with loops over runtime sizes and libm tanhf, the table lookup
// with floor and branches), and the ratio.
//
//   adp_bench_tick [--out FILE] [Google Benchmark flags]
//
// Runs each benchmark five times (unless --benchmark_repetitions says
// otherwise), prints the Google Benchmark table, then one line per pair
// with the least CPU time of the repetitions and their median, and writes
// FILE (default: <build>/reports/bench.json). Figures, not a test: timings
// depend on the machine and its load; the targets (policy tick under 30 ns,
// at least 2x faster than the baseline) are printed beside them.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <exception>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "adp/controller.hpp"
#include "adp/files/files.hpp"
#include "adp/params.hpp"
#include "perf_params.hpp"

namespace {

using Shape = adp::PaperShape;
using Params = adp::Params<Shape>;
constexpr int n = Shape::n, m = Shape::m;
constexpr std::uint32_t kSeed = 20240607u;
// The firmware networks' host SIMD path (activation.hpp, mlp.hpp).
#ifdef ADP_SIMD
constexpr const char* kSimd = "ADP_SIMD: layers of four units four lanes at a time";
#else
constexpr const char* kSimd = "none: scalar loops";
#endif

struct Backend {
  float x[n] = {};
  float v[m] = {};
  adp::Telemetry<n, m> last{};
  std::uint32_t clock = 0;
  std::uint32_t now() noexcept { return ++clock; }
  void read_state(float* out) noexcept {
    for (int i = 0; i < n; ++i) out[i] = x[i];
  }
  void write_command(const float* cmd) noexcept {
    for (int j = 0; j < m; ++j) v[j] = cmd[j];
  }
  void record(const adp::Telemetry<n, m>& t) noexcept { last = t; }
};

// 1024 states inside the envelope, cycled through.
std::vector<float> make_states() {
  adp::perf::Lcg rng{99u};
  std::vector<float> s(1024 * n);
  for (auto& v : s) v = 3.9f * rng.symmetric();
  return s;
}

const std::vector<float>& states() {
  static const std::vector<float> s = make_states();
  return s;
}

std::vector<std::uint8_t> make_blob() {
  std::vector<std::uint8_t> b(adp::blob::total_bytes(Shape::dims()));
  adp::perf::serialise<Shape>(adp::perf::make_params<Shape>(kSeed), adp::perf::make_adaptation<Shape::m>(), b.data());
  return b;
}

// ---- the baseline: the same computation written plainly -------------------

struct PlainLayer {
  int in, out;
  std::vector<float> w, b;  // w[o * in + i]
  bool tanh_out;
};

struct PlainNet {
  std::vector<PlainLayer> layers;
  void forward(const float* x, float* y) const {
    std::vector<float> a(x, x + layers.front().in), z;
    for (const auto& l : layers) {
      z.assign(static_cast<std::size_t>(l.out), 0.0f);
      for (int o = 0; o < l.out; ++o) {
        float s = l.b[static_cast<std::size_t>(o)];
        for (int i = 0; i < l.in; ++i)
          s += l.w[static_cast<std::size_t>(o * l.in + i)] * a[static_cast<std::size_t>(i)];
        z[static_cast<std::size_t>(o)] = l.tanh_out ? std::tanh(s) : s;
      }
      a.swap(z);
    }
    for (int j = 0; j < layers.back().out; ++j) y[j] = a[static_cast<std::size_t>(j)];
  }
};

template <class D>
PlainLayer plain_layer(const D& d, bool tanh_out) {
  return PlainLayer{D::in, D::out, std::vector<float>(d.w, d.w + D::in * D::out), std::vector<float>(d.b, d.b + D::out),
                    tanh_out};
}

// Dead-zone inverse lookup the plain way: floor, branches per side.
float plain_lookup(const adp::InverseTable<Shape::lut_points>& t, float u) {
  constexpr int L = Shape::lut_points;
  if (std::isnan(u)) u = t.u_min;
  if (u < t.u_min) u = t.u_min;
  if (u > t.u_max) u = t.u_max;
  if (u == 0.0f) return 0.0f;
  const float* vt = u > 0.0f ? t.v_pos : t.v_neg;
  const float range = u > 0.0f ? t.u_max : -t.u_min;
  const float a = std::fabs(u) / range * static_cast<float>(L - 1);
  int i = static_cast<int>(std::floor(a));
  if (i > L - 2) i = L - 2;
  const float f = a - static_cast<float>(i);
  return vt[i] + f * (vt[i + 1] - vt[i]);
}

struct Plain {
  const Params* p;
  PlainNet action;
  explicit Plain(const Params& params)
      : p(&params), action{{plain_layer(params.action.layer, true), plain_layer(params.action.rest.layer, true)}} {}

  void policy(Backend& hal) const {
    float x[n], xn[n], y[m], v[m];
    hal.read_state(x);
    bool ok = true;
    for (int i = 0; i < n; ++i) {
      float xi = x[i];
      if (!std::isfinite(xi)) {
        ok = false;
        xi = 0.0f;
      }
      if (xi < p->envelope_min[i]) ok = false, xi = p->envelope_min[i];
      if (xi > p->envelope_max[i]) ok = false, xi = p->envelope_max[i];
      xn[i] = (xi - p->state_offset[i]) * p->state_scale[i];
    }
    action.forward(xn, y);
    for (int j = 0; j < m; ++j) {
      float c = plain_lookup(p->table[j], p->action_out_offset[j] + p->action_out_scale[j] * y[j]);
      c = std::fmin(std::fmax(c, p->command_min[j]), p->command_max[j]);
      v[j] = ok ? c : p->command_neutral[j];
    }
    hal.write_command(v);
  }
};

// ---- the fixture -------------------------------------------------------------

struct Fixture {
  Backend hal;
  adp::Controller<Shape, Backend> controller{hal};
  std::vector<std::uint8_t> blob = make_blob();
  Fixture() {
    if (controller.init(blob.data(), blob.size()) != adp::blob::Status::Ok) {
      std::fprintf(stderr, "adp_bench_tick: the benchmark blob was refused\n");
      std::exit(1);
    }
  }
};

Fixture& fixture() {
  static Fixture f;
  return f;
}

// The firmware's policy path (the steps of Controller::tick up to the
// command write, as tests/target/timing.cpp measures them on the target).
void firmware_policy(const Params& p, bool armed, Backend& hal) noexcept {
  using adp::detail::clamp_nan_low;
  using adp::detail::select;
  float x[n], xn[n], y[m], v[m];
  hal.read_state(x);
  bool ok = armed;
  for (int i = 0; i < n; ++i) {
    const float xi = x[i];
    const bool fi = adp::detail::is_finite(xi);
    const float xc = clamp_nan_low(xi, p.envelope_min[i], p.envelope_max[i]);
    ok = ok & fi & (xc == xi);
    xn[i] = (select(fi, xc, 0.0f) - p.state_offset[i]) * p.state_scale[i];
  }
  p.action.forward(xn, y);
  for (int j = 0; j < m; ++j) {
    const float u = p.action_out_offset[j] + p.action_out_scale[j] * y[j];
    const float vj = clamp_nan_low(p.table[j].lookup(u).v, p.command_min[j], p.command_max[j]);
    v[j] = select(ok, vj, p.command_neutral[j]);
  }
  hal.write_command(v);
}

// The states' address and index mask are locals, so the ClobberMemory
// below does not make every iteration reload them from the vector.
template <class F>
void cycle_states(benchmark::State& st, Backend& hal, F&& f) {
  const float* s = states().data();
  const std::size_t mask = states().size() - 1;
  std::size_t k = 0;
  for (auto _ : st) {
    hal.x[0] = s[k];
    hal.x[1] = s[k + 1];
    k = (k + n) & mask;
    f();
    benchmark::DoNotOptimize(hal.v[0]);
    benchmark::ClobberMemory();
  }
}

void BM_network_firmware(benchmark::State& st) {
  auto& f = fixture();
  float y[m];
  cycle_states(st, f.hal, [&] {
    f.controller.params().action.forward(f.hal.x, y);
    f.hal.v[0] = y[0];
  });
}

void BM_network_baseline(benchmark::State& st) {
  auto& f = fixture();
  static const Plain plain(f.controller.params());
  float y[m];
  cycle_states(st, f.hal, [&] {
    plain.action.forward(f.hal.x, y);
    f.hal.v[0] = y[0];
  });
}

void BM_policy_tick_firmware(benchmark::State& st) {
  auto& f = fixture();
  cycle_states(st, f.hal, [&] { firmware_policy(f.controller.params(), f.controller.armed(), f.hal); });
}

void BM_policy_tick_baseline(benchmark::State& st) {
  auto& f = fixture();
  static const Plain plain(f.controller.params());
  cycle_states(st, f.hal, [&] { plain.policy(f.hal); });
}

void BM_full_tick_firmware(benchmark::State& st) {
  auto& f = fixture();
  cycle_states(st, f.hal, [&] { f.controller.tick(); });
}

BENCHMARK(BM_network_firmware);
BENCHMARK(BM_network_baseline);
BENCHMARK(BM_policy_tick_firmware);
BENCHMARK(BM_policy_tick_baseline);
BENCHMARK(BM_full_tick_firmware);

// Keeps, per benchmark, the least CPU time per iteration over its
// repetitions (the figure reported: on a shared machine load only ever adds
// time, and wall time also counts the time the thread waits for a core),
// that repetition's wall time and the median CPU time. The console table is
// printed as usual, one row per repetition and the aggregates.
class Collector : public benchmark::ConsoleReporter {
 public:
  struct Figures {
    double ns = 0, wall_ns = 0;
    std::vector<double> all;
    double median() const {
      std::vector<double> v = all;
      std::sort(v.begin(), v.end());
      const std::size_t k = v.size() / 2;
      return v.empty() ? 0.0 : v.size() % 2 ? v[k] : 0.5 * (v[k - 1] + v[k]);
    }
  };
  std::map<std::string, Figures> runs;
  void ReportRuns(const std::vector<Run>& rs) override {
    for (const auto& r : rs) {
      if (r.error_occurred || r.run_type != Run::RT_Iteration) continue;
      Figures& f = runs[r.run_name.function_name];
      const double cpu = r.GetAdjustedCPUTime();  // default unit: ns
      if (f.all.empty() || cpu < f.ns) f.ns = cpu, f.wall_ns = r.GetAdjustedRealTime();
      f.all.push_back(cpu);
    }
    ConsoleReporter::ReportRuns(rs);
  }
};

}  // namespace

int main(int argc, char** argv) {
  std::string out = ADP_BENCH_REPORT;
  std::vector<char*> args;
  for (int i = 0; i < argc; ++i) {
    if (std::strcmp(argv[i], "--out") == 0 && i + 1 < argc) {
      out = argv[++i];
      continue;
    }
    args.push_back(argv[i]);
  }
  // Five repetitions unless the caller chose a number. The figures are
  // taken from the repetitions, which the aggregates-only flags hide from
  // this reporter.
  static char repetitions[] = "--benchmark_repetitions=5";
  bool chosen = false;
  for (const char* a : args) {
    chosen = chosen || std::strncmp(a, "--benchmark_repetitions", 23) == 0;
    if (std::strstr(a, "aggregates_only") != nullptr) {
      std::fprintf(stderr, "adp_bench_tick: %s is not supported: the report is taken from every repetition\n", a);
      return 2;
    }
  }
  if (!chosen) args.insert(args.begin() + 1, repetitions);
  int bargc = static_cast<int>(args.size());
  benchmark::Initialize(&bargc, args.data());
  if (benchmark::ReportUnrecognizedArguments(bargc, args.data())) return 2;
  Collector collector;
  benchmark::RunSpecifiedBenchmarks(&collector);

  auto figures = [&](const char* name) {
    const auto it = collector.runs.find(name);
    return it == collector.runs.end() ? Collector::Figures{} : it->second;
  };
  auto get = [&](const char* name) { return figures(name).ns; };
  auto wall = [&](const char* name) { return figures(name).wall_ns; };
  auto median = [&](const char* name) { return figures(name).median(); };
  const std::size_t repeats = figures("BM_policy_tick_firmware").all.size();
  const double net = get("BM_network_firmware"), net_base = get("BM_network_baseline");
  const double pol = get("BM_policy_tick_firmware"), pol_base = get("BM_policy_tick_baseline");
  const double full = get("BM_full_tick_firmware");
  if (net <= 0.0 || pol <= 0.0 || full <= 0.0) {
    std::fprintf(stderr, "adp_bench_tick: a benchmark did not run (filtered out?)\n");
    return 1;
  }
  std::printf("ns per call, CPU time, least of %zu repetitions (median in brackets):\n", repeats);
  std::printf("network:     %.2f ns (%.2f)  baseline %.2f ns (%.2f)  ratio %.2fx\n", net, median("BM_network_firmware"),
              net_base, median("BM_network_baseline"), net_base / net);
  std::printf("policy tick: %.2f ns (%.2f)  baseline %.2f ns (%.2f)  ratio %.2fx  (targets: < 30 ns, >= 2x)\n", pol,
              median("BM_policy_tick_firmware"), pol_base, median("BM_policy_tick_baseline"), pol_base / pol);
  std::printf("full tick:   %.2f ns (%.2f)\n", full, median("BM_full_tick_firmware"));
  std::ostringstream f;
  f << "{\n"
    << "  \"shape\": \"PaperShape (action 2-8-1, critic 2-8-1, model 3-12-2, 97 table nodes)\",\n"
    << "  \"network_ns\": " << net << ",\n"
    << "  \"network_baseline_ns\": " << net_base << ",\n"
    << "  \"network_speedup\": " << net_base / net << ",\n"
    << "  \"policy_tick_ns\": " << pol << ",\n"
    << "  \"policy_tick_baseline_ns\": " << pol_base << ",\n"
    << "  \"policy_tick_speedup\": " << pol_base / pol << ",\n"
    << "  \"full_tick_ns\": " << full << ",\n"
    << "  \"time\": \"CPU time per call (ns), the least of the repetitions; that repetition's wall time in "
       "wall_ns, the median CPU time in median_ns\",\n"
    << "  \"repetitions\": " << repeats << ",\n"
    << "  \"median_ns\": {\"network\": " << median("BM_network_firmware")
    << ", \"network_baseline\": " << median("BM_network_baseline")
    << ", \"policy_tick\": " << median("BM_policy_tick_firmware")
    << ", \"policy_tick_baseline\": " << median("BM_policy_tick_baseline")
    << ", \"full_tick\": " << median("BM_full_tick_firmware") << "},\n"
    << "  \"wall_ns\": {\"network\": " << wall("BM_network_firmware")
    << ", \"network_baseline\": " << wall("BM_network_baseline")
    << ", \"policy_tick\": " << wall("BM_policy_tick_firmware")
    << ", \"policy_tick_baseline\": " << wall("BM_policy_tick_baseline")
    << ", \"full_tick\": " << wall("BM_full_tick_firmware") << "},\n"
    << "  \"compiler_flags\": \"" << ADP_BENCH_FLAGS << "\",\n"
    << "  \"simd\": \"" << kSimd << "\",\n"
    << "  \"targets\": {\"policy_tick_ns_below\": 30, \"speedup_at_least\": 2}\n"
    << "}\n";
  try {
    adp::files::Transaction file;  // written whole or not at all
    file.write(out, f.str());
    file.commit();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "adp_bench_tick: %s\n", e.what());
    return 1;
  }
  std::printf("wrote %s\n", out.c_str());
  return 0;
}
