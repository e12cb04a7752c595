#include "collect.hpp"

#include <algorithm>

#include <cmath>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>

#include "adp/blob_reader.hpp"
#include "adp/controller.hpp"
#include "adp/files/files.hpp"
#include "adp/hal/interfaces.hpp"
#include "adp/telemetry.hpp"
#include "blob_io.hpp"
#include "excite.hpp"
#include "random.hpp"
#include "resources.hpp"
#include "shapes.hpp"

namespace adp::cli {

using Eigen::MatrixXd;
using Eigen::VectorXd;

namespace {

// The log's sensors: Gaussian noise of sigma per entry, then rounding to the
// resolution (0: none). The plant's own state is never touched.
class Measurement {
 public:
  Measurement(const VectorXd& sigma, const VectorXd& resolution, std::uint64_t seed)
      : sigma_(sigma), resolution_(resolution), noise_(seed) {}
  VectorXd operator()(const VectorXd& x) {
    VectorXd y = x;
    for (Eigen::Index i = 0; i < y.size(); ++i) {
      if (sigma_(i) > 0) y(i) += sigma_(i) * noise_();
      if (resolution_(i) > 0) y(i) = resolution_(i) * std::round(y(i) / resolution_(i));
    }
    return y;
  }

 private:
  VectorXd sigma_, resolution_;
  Gauss noise_;
};

bool inside(const VectorXd& x, const Config& c) {
  return x.allFinite() && (x.array() >= c.train_min.array()).all() && (x.array() <= c.train_max.array()).all();
}

VectorXd outputs(const Config& c, const VectorXd& v) {
  VectorXd u(c.m);
  for (int j = 0; j < c.m; ++j) u(j) = c.dead_zone[static_cast<std::size_t>(j)].output(v(j));
  return u;
}

// The firmware controller on a blob, reading the log's measured state: the
// closed loop's controller = "blob". A reset re-arms it (a new episode).
template <int N, int M>
struct LoggingHal {
  float reading[N] = {};
  float command[M] = {};
  std::uint32_t clock = 0;
  hal::ParamView blob{nullptr, 0};
  std::uint32_t now() noexcept { return clock++; }
  void read_state(float* x) noexcept {
    for (int i = 0; i < N; ++i) x[i] = reading[i];
  }
  void write_command(const float* v) noexcept {
    for (int j = 0; j < M; ++j) command[j] = v[j];
  }
  void record(const Telemetry<N, M>&) noexcept {}
  hal::ParamView params() noexcept { return blob; }
};

using Policy = std::function<VectorXd(const VectorXd& x_measured, bool reset)>;

Policy blob_policy(const Config& c) {
  const std::string text =
      files::read_file(c.collect.params, input_limits().blob, "parameter blob (collect.params)", input_limit_hint());
  auto bytes = std::make_shared<std::vector<std::uint8_t>>(text.begin(), text.end());
  // Any blob of the plant's shape may stabilise the loop, so its provenance
  // is not held against this config (read_blob would).
  blobio::Decoded dec;
  try {
    dec = blobio::read(*bytes);
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(c.collect.params + ": " + e.what());
  }
  if (dec.dims.n_states != c.n || dec.dims.m_inputs != c.m)
    throw std::runtime_error(c.collect.params + ": the closed-loop controller's blob has " + dims_text(dec.dims) +
                             ", the config's plant n=" + std::to_string(c.n) + " m=" + std::to_string(c.m));
  Policy out;
  with_shape(dec.dims, [&](auto shape) {
    using S = decltype(shape);
    using Hal = LoggingHal<S::n, S::m>;
    struct Loop {
      Hal hal;
      Controller<S, Hal> controller{hal};
      std::shared_ptr<std::vector<std::uint8_t>> bytes;
    };
    auto loop = std::make_shared<Loop>();
    loop->bytes = bytes;
    loop->hal.blob = hal::ParamView{bytes->data(), bytes->size()};
    const std::string path = c.collect.params;
    out = [loop, path](const VectorXd& x, bool reset) {
      if (reset) {
        const blob::Status st = loop->controller.init(loop->bytes->data(), loop->bytes->size());
        if (st != blob::Status::Ok)
          throw std::runtime_error(path + ": the closed-loop controller refused its blob: " + blob::status_name(st));
      }
      for (int i = 0; i < S::n; ++i) loop->hal.reading[i] = static_cast<float>(x(i));
      loop->controller.tick();
      VectorXd v(S::m);
      for (int j = 0; j < S::m; ++j) v(j) = static_cast<double>(loop->hal.command[j]);
      return v;
    };
  });
  return out;
}

}  // namespace

DataLog collect(const Config& c, int samples, std::uint64_t seed) {
  require_simulator(c, "collect");
  const CollectSettings& k = c.collect;
  const auto plant = sim::make_plant(c.plant);
  Measurement sense(k.sensor_noise, k.sensor_resolution, seed ^ 0x5EA50Bull);
  Measurement read_output(k.output_noise, k.output_resolution, seed ^ 0x7F5EEDull);
  DataLog log;
  log.n = c.n;
  log.m = c.m;
  log.X.resize(c.n, samples);
  log.V.resize(c.m, samples);
  log.U.resize(c.m, samples);
  log.Xnext.resize(c.n, samples);
  log.run.assign(static_cast<std::size_t>(samples), 0);
  log.chained.assign(static_cast<std::size_t>(samples), 0);
  // What the log would say of itself written as transition rows with an
  // episode column (datalog_csv); no file, so no path.
  log.info.run_columns = "episode";
  log.info.rows = samples;
  Uniform rng(seed);

  if (k.mode == "states") {
    // Independent transitions: each row its own run (the x and x_next
    // readings are separate measurements).
    for (int t = 0; t < samples; ++t) {
      VectorXd x(c.n), v(c.m);
      for (int i = 0; i < c.n; ++i) x(i) = rng(c.train_min(i), c.train_max(i));
      for (int j = 0; j < c.m; ++j) v(j) = rng(c.command_min(j), c.command_max(j));
      const VectorXd u = outputs(c, v);
      log.X.col(t) = sense(x);
      log.V.col(t) = v;
      log.U.col(t) = read_output(u);
      log.Xnext.col(t) = sense(plant->step(x, u));
      log.run[static_cast<std::size_t>(t)] = t;
    }
    log.info.runs = samples;
    return log;
  }

  // Episodes: from rest or a random state, under the excitation (open loop)
  // or the controller plus the excitation as a dither (closed loop); an
  // episode ends after episode_length ticks or where the state leaves the
  // training envelope. Each reading serves as one transition's x_next and
  // the next one's x.
  Excitation signal(c, seed + 1);
  Policy policy;
  if (k.mode == "closed_loop") {
    if (k.controller == "blob") {
      policy = blob_policy(c);
    } else {
      const MatrixXd K = k.feedback;
      policy = [K](const VectorXd& x, bool) { return VectorXd(-K * x); };
    }
  }
  const VectorXd mid = 0.5 * (c.command_min + c.command_max);
  int t = 0;
  Eigen::Index episode = 0;
  while (t < samples) {
    VectorXd x = VectorXd::Zero(c.n);
    if (k.start == "random")
      for (int i = 0; i < c.n; ++i) x(i) = rng(c.train_min(i), c.train_max(i));
    VectorXd xm = sense(x);
    for (int s = 0; s < k.episode_length && t < samples; ++s) {
      VectorXd v = signal.next();
      if (policy) v = policy(xm, s == 0) + k.dither * (v - mid);
      v = v.cwiseMax(c.command_min).cwiseMin(c.command_max);
      const VectorXd u = outputs(c, v);
      const VectorXd x_next = plant->step(x, u);
      const VectorXd xm_next = sense(x_next);
      log.X.col(t) = xm;
      log.V.col(t) = v;
      log.U.col(t) = read_output(u);
      log.Xnext.col(t) = xm_next;
      log.run[static_cast<std::size_t>(t)] = episode;
      const bool last = s + 1 == k.episode_length || !inside(x_next, c);
      log.chained[static_cast<std::size_t>(t)] = last || t + 1 == samples ? 0 : 1;
      ++t;
      x = x_next;
      xm = xm_next;
      if (last) break;
    }
    ++episode;
  }
  log.info.runs = episode;
  log.info.chained = std::count(log.chained.begin(), log.chained.end(), 1);
  return log;
}

}  // namespace adp::cli
