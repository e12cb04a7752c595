// Host benchmark of the trainer against network width and state dimension:
// CPU seconds per HDP iteration (adp::hdp::train with Levenberg-Marquardt,
// the dominant stage) and per Levenberg-Marquardt step of the model
// identification (adp::trainer::identify_model), for n = 2, 4, 8 states and
// hidden sizes 8, 16, 32 (critic, action and model networks all that wide;
// m = 1), the same grid as the target's scale study
// (tests/target/timing_scale.cpp).
//
//   adp_bench_trainer [--out FILE]
//
// Prints one line per case and writes FILE (default:
// <build>/reports/trainer_scale.json). Figures, not a test: timings depend on
// the machine and its load (CPU time is reported for that reason; wall time
// is kept beside it), each the least of 3 runs. Takes about half a minute.
//
// The plant needs no simulator: a lightly damped chain of n/2 unit masses
// between two walls (springs 1.5, dampers 0.5, 0.1 s semi-implicit Euler
// steps, the force on the first mass the input), as x' = A x + B u with the
// identity as dead-zone, given to HDP through the IdentifiedPlant functions as
// tests/test_hdp.cpp does for n = 2. The work per iteration does not depend
// on what the plant is, only on n, the widths and the sample counts.
//
// Method. HDP: 1000 training and 200 held-out states uniform on [-1, 1]^n,
// gamma 0.35, Q = I, R = 0.1. The first iteration fits from scratch (60 LM
// steps per network, the later ones 20, hdp.cpp) and train ends with a
// final action fit, so the figure is the steady-state iteration:
// (CPU(5 iterations) - CPU(1 iteration)) / 4 of two runs from the same seed.
// Identification: the (n+1)-h-n model network on 1000 transitions from
// random states and inputs (800 fitted, 200 held out), 10 LM steps with
// every stopping test off, CPU time over the steps taken (rejected steps
// count, as in FitReport). The dead-zone network (1-12-1) does not depend on
// n or the width and is left out.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <exception>
#include <stdexcept>
#include <string>
#include <vector>

#include <malloc.h>

#include <Eigen/Eigenvalues>
#include <nlohmann/json.hpp>

#include "adp/files/files.hpp"
#include "adp/hdp/hdp.hpp"
#include "adp/trainer/identify.hpp"

namespace {

using adp::hdp::Mat;
using adp::hdp::Vec;

constexpr int kIterations = 5, kRepeats = 3;
constexpr int kTrain = 1000, kHoldout = 200;
constexpr int kModelSamples = 1000, kModelSteps = 10;
constexpr double kGamma = 0.35, kR = 0.1, kULimit = 4.0;

struct Chain {
  Mat A, B;
};

// n/2 masses between two walls: positions x_{2k}, velocities x_{2k+1}.
Chain chain(int n) {
  const int masses = n / 2;
  const double dt = 0.1, spring = 1.5, damper = 0.5, gain = 0.4;
  Mat K = Mat::Zero(masses, masses);  // stiffness
  for (int k = 0; k < masses; ++k) {
    K(k, k) = 2.0 * spring;
    if (k > 0) K(k, k - 1) = -spring;
    if (k + 1 < masses) K(k, k + 1) = -spring;
  }
  // v' = v + dt (-K p - d v + b u),  p' = p + dt v'
  const Mat I = Mat::Identity(masses, masses);
  const Mat Av_p = -dt * K, Av_v = (1.0 - dt * damper) * I;
  Chain c{Mat::Zero(n, n), Mat::Zero(n, 1)};
  for (int i = 0; i < masses; ++i)
    for (int j = 0; j < masses; ++j) {
      c.A(2 * i + 1, 2 * j) = Av_p(i, j);
      c.A(2 * i + 1, 2 * j + 1) = Av_v(i, j);
      c.A(2 * i, 2 * j) = I(i, j) + dt * Av_p(i, j);
      c.A(2 * i, 2 * j + 1) = dt * Av_v(i, j);
    }
  c.B(1, 0) = gain * dt;
  c.B(0, 0) = gain * dt * dt;
  return c;
}

double spectral_radius(const Mat& A) { return Eigen::EigenSolver<Mat>(A, false).eigenvalues().cwiseAbs().maxCoeff(); }

adp::hdp::IdentifiedPlant identified(const Chain& c) {
  adp::hdp::IdentifiedPlant id;
  id.n = static_cast<int>(c.A.rows());
  id.m = 1;
  id.model = [c](const Vec& x, const Vec& u, Mat* dfdu) -> Vec {
    if (dfdu != nullptr) *dfdu = c.B;
    return c.A * x + c.B * u;
  };
  id.dead_zone = {[](double v) { return v; }};
  id.inverse = {[](double u) { return u; }};
  id.command_min = Vec::Constant(1, -kULimit);
  id.command_max = Vec::Constant(1, kULimit);
  id.output_min = id.command_min;
  id.output_max = id.command_max;
  return id;
}

// Uniform on [-limit, limit] from a fixed linear congruential sequence.
Mat uniform(int rows, int count, std::uint64_t seed, double limit) {
  Mat X(rows, count);
  std::uint64_t s = seed;
  for (int k = 0; k < count; ++k)
    for (int i = 0; i < rows; ++i) {
      s = s * 6364136223846793005ULL + 1442695040888963407ULL;
      X(i, k) = limit * (-1.0 + 2.0 * static_cast<double>(s >> 11) * (1.0 / 9007199254740992.0));
    }
  return X;
}

adp::hdp::Options options(int n, int hidden, int iterations) {
  adp::hdp::Options o;
  o.gamma = kGamma;
  o.Q = Mat::Identity(n, n);
  o.r_diag = Vec::Constant(1, kR);
  o.n_star = 1000;
  o.critic_hidden = hidden;
  o.action_hidden = hidden;
  o.optimizer = adp::hdp::Optimizer::LevenbergMarquardt;
  o.iterations = iterations;
  o.seed = 3;
  o.state_offset = Vec::Zero(n);
  o.state_scale = Vec::Ones(n);
  return o;
}

// The least CPU seconds of kRepeats calls of f (and that call's wall
// seconds): the machine's load only ever adds time.
struct Timing {
  double cpu = 1e300, wall = 0;
};

template <class F>
Timing best_of(F&& f) {
  Timing best;
  for (int r = 0; r < kRepeats; ++r) {
    const std::clock_t c0 = std::clock();
    const auto w0 = std::chrono::steady_clock::now();
    f();
    const double cpu = static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
    if (cpu < best.cpu) best = {cpu, std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count()};
  }
  return best;
}

nlohmann::json run_case(int n, int hidden) {
  const Chain c = chain(n);
  const auto id = identified(c);
  const Mat train = uniform(n, kTrain, 11, 1.0), hold = uniform(n, kHoldout, 12, 1.0);
  const Vec x0 = Vec::Constant(n, 0.5);

  adp::hdp::Result r1, rk;
  const Timing t1 = best_of([&] { r1 = adp::hdp::train(id, options(n, hidden, 1), train, hold, x0); });
  const Timing tk = best_of([&] { rk = adp::hdp::train(id, options(n, hidden, kIterations), train, hold, x0); });
  int fixed_point_steps = 0;  // worst greedy fixed-point steps per sample over the iterations
  for (const auto& it : rk.history) fixed_point_steps = std::max(fixed_point_steps, it.fixed_point_max_steps);

  // Model identification on random transitions.
  const Mat X = uniform(n, kModelSamples, 21, 1.0), U = uniform(1, kModelSamples, 22, kULimit);
  const Mat Xnext = c.A * X + c.B * U;
  adp::trainer::ModelIdentifyOptions mo;
  mo.hidden = hidden;
  mo.lm.max_iterations = kModelSteps;
  mo.lm.gradient_tolerance = 0;
  mo.lm.cost_tolerance = 0;
  mo.lm.early_stopping.patience = 0;
  int model_weights = 0, model_steps = 0;
  const Timing tm = best_of([&] {
    const auto mi = adp::trainer::identify_model(X, U, Xnext, mo);
    model_weights = static_cast<int>(mi.net.network().parameter_count());
    model_steps = mi.fit.iterations;
  });

  const auto critic_weights = rk.critic.parameter_count(), action_weights = rk.action.parameter_count();
  const double per_iteration = (tk.cpu - t1.cpu) / (kIterations - 1);
  const double per_step = tm.cpu / std::max(1, model_steps);
  // A difference at or below zero means the load swamped the measurement; its
  // logarithm would turn every growth exponent into NaN, so no report is written.
  if (!(per_iteration > 0) || !(per_step > 0))
    throw std::runtime_error("n=" + std::to_string(n) + " hidden=" + std::to_string(hidden) +
                             ": non-positive time per HDP iteration (" + std::to_string(per_iteration) +
                             " s) or per LM step (" + std::to_string(per_step) +
                             " s); the machine was too busy to measure, rerun on an idle machine");
  std::printf(
      "n=%d hidden=%-2d  HDP %.4f s/iteration (critic+action %ld weights; 1-iteration run %.3f s, "
      "%d-iteration run %.3f s CPU)  model identification %.4f s/LM step (%ld weights, %d steps)\n",
      n, hidden, per_iteration, static_cast<long>(critic_weights + action_weights), t1.cpu, kIterations, tk.cpu,
      per_step, static_cast<long>(model_weights), model_steps);
  std::fflush(stdout);
  return nlohmann::json{
      {"n", n},
      {"hidden", hidden},
      {"plant_spectral_radius", spectral_radius(c.A)},
      {"critic_weights", critic_weights},
      {"action_weights", action_weights},
      {"hdp_seconds_per_iteration", per_iteration},
      {"hdp_cpu_seconds", {{"iterations_1", t1.cpu}, {"iterations_" + std::to_string(kIterations), tk.cpu}}},
      {"hdp_wall_seconds", {{"iterations_1", t1.wall}, {"iterations_" + std::to_string(kIterations), tk.wall}}},
      {"hdp_runs_iterations", {r1.iterations, rk.iterations}},
      {"hdp_fixed_point_max_steps", fixed_point_steps},
      {"model_weights", model_weights},
      {"identify_seconds_per_lm_step", per_step},
      {"identify_lm_steps", model_steps},
      {"identify_cpu_seconds", tm.cpu},
      {"identify_wall_seconds", tm.wall},
  };
}

// Least-squares slope of log y against log x.
double log_slope(const std::vector<double>& x, const std::vector<double>& y) {
  double mx = 0, my = 0;
  for (std::size_t i = 0; i < x.size(); ++i) mx += std::log(x[i]), my += std::log(y[i]);
  mx /= static_cast<double>(x.size());
  my /= static_cast<double>(y.size());
  double sxy = 0, sxx = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    sxy += (std::log(x[i]) - mx) * (std::log(y[i]) - my);
    sxx += (std::log(x[i]) - mx) * (std::log(x[i]) - mx);
  }
  return sxy / sxx;
}

}  // namespace

int main(int argc, char** argv) {
  std::string out = ADP_BENCH_TRAINER_REPORT;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--out") == 0 && i + 1 < argc) {
      out = argv[++i];
    } else {
      std::fprintf(stderr, "adp_bench_trainer: unknown argument '%s' (usage: adp_bench_trainer [--out FILE])\n",
                   argv[i]);
      return 2;
    }
  }
  // glibc serves blocks above its mmap threshold (128 KiB, then the largest
  // freed so far) by mmap and gives them back on free, so a fresh process
  // pays page faults on every LM step's Jacobian, by an amount that depends
  // on what ran before (measured: HDP n = 4, h = 16 took 0.77 s CPU, 2 of
  // every 5 s in the kernel, after n = 2 alone, and 0.25 s in this sweep).
  // Fixed thresholds above the largest block (the n = 8, h = 32 model
  // Jacobian, 30 MB) keep the heap warm and the cases independent of order.
  mallopt(M_MMAP_THRESHOLD, 64 << 20);
  mallopt(M_TRIM_THRESHOLD, 256 << 20);
  nlohmann::json cases = nlohmann::json::array();
  try {
    for (int n : {2, 4, 8})
      for (int hidden : {8, 16, 32}) cases.push_back(run_case(n, hidden));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "adp_bench_trainer: %s\n", e.what());
    return 1;
  }

  // Growth exponents: per n, s/iteration ~ hidden^p; over all cases,
  // s/iteration ~ weights^p (critic + action for HDP, model for identification).
  nlohmann::json exponents;
  std::vector<double> w_all, t_all, mw_all, mt_all;
  for (int n : {2, 4, 8}) {
    std::vector<double> h, t, mt;
    for (const auto& c : cases)
      if (c["n"] == n) {
        h.push_back(c["hidden"].get<double>());
        t.push_back(c["hdp_seconds_per_iteration"].get<double>());
        mt.push_back(c["identify_seconds_per_lm_step"].get<double>());
        w_all.push_back(c["critic_weights"].get<double>() + c["action_weights"].get<double>());
        t_all.push_back(t.back());
        mw_all.push_back(c["model_weights"].get<double>());
        mt_all.push_back(mt.back());
      }
    exponents["hdp_vs_hidden"]["n=" + std::to_string(n)] = log_slope(h, t);
    exponents["identify_vs_hidden"]["n=" + std::to_string(n)] = log_slope(h, mt);
  }
  exponents["hdp_vs_weights"] = log_slope(w_all, t_all);
  exponents["identify_vs_weights"] = log_slope(mw_all, mt_all);
  std::printf(
      "growth exponents (log-log slopes): HDP s/iteration vs critic+action weights %.2f; model "
      "identification s/LM step vs model weights %.2f\n",
      exponents["hdp_vs_weights"].get<double>(), exponents["identify_vs_weights"].get<double>());

  const nlohmann::json report{
      {"cases", cases},
      {"exponents", exponents},
      {"method",
       "CPU seconds. HDP: adp::hdp::train (LM) on a damped spring chain x' = A x + B u (identity dead-zone), "
       "1000 training and 200 held-out states on [-1,1]^n, gamma 0.35, Q = I, R = 0.1, critic and action n-h-1; "
       "s/iteration = (CPU of a 5-iteration run - CPU of a 1-iteration run) / 4 (steady-state iterations, 20 LM "
       "steps per network at most). Each CPU time the least of 3 runs. Identification: adp::trainer::identify_model, "
       "(n+1)-h-n model on 800 of 1000 random "
       "transitions, 10 LM steps, stopping tests off; s per LM step. The dead-zone network does not scale with n "
       "or h and is left out. glibc's mmap and trim thresholds fixed at 64 and 256 MiB (a warm heap; "
       "tests/bench/bench_trainer.cpp)"},
      {"compiler_flags", ADP_BENCH_FLAGS},
  };
  try {
    adp::files::Transaction file;  // written whole or not at all
    file.write(out, report.dump(2) + "\n");
    file.commit();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "adp_bench_trainer: %s\n", e.what());
    return 1;
  }
  std::printf("wrote %s\n", out.c_str());
  return 0;
}
