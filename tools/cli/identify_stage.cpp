// identify: the dead-zone and model networks from a data log.
#include "pipeline.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>
#include <set>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "adp/format.hpp"
#include "provenance.hpp"
#include "resources.hpp"

namespace adp::cli {

using Eigen::MatrixXd;
using Eigen::VectorXd;

namespace {

json vec(const VectorXd& v) {
  json a = json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) a.push_back(std::isfinite(v(i)) ? json(v(i)) : json(nullptr));
  return a;
}

json number_or_null(double x) { return std::isfinite(x) ? json(x) : json(nullptr); }

// On the exact path, the largest miss of the identified dead-zone over the
// samples, as a share of the outputs' span, that a smooth dead-zone's own
// fit stays under.
constexpr double kExactMiss = 1e-3;

// How messages name a log: its file, or "data log" for one collected in memory.
std::string log_name(const DataLog& log) { return log.info.path.empty() ? std::string("data log") : log.info.path; }

// Where a log's dead-zone data is not monotone because of a few glitches:
// the rows of input j whose output lies outside the range a rising
// dead-zone gives it, from the median output of the 10 rows below it in v
// to that of the 10 above (a side with fewer than 5 rows, at the ends of
// the range, bounds nothing), by more than 3 times the distance at rank
// max(10, N / 100) from the top. The 3 farthest are named, by line, and how
// many more there are. Many rows off by as much (a dead-zone that really
// falls, or command limits beyond its monotone range) name none: "" then.
std::string glitch_hint(const DataLog& log, int j) {
  constexpr Eigen::Index kSide = 10;
  const Eigen::Index N = log.size();
  if (log.line.empty() || N < 2 * kSide) return "";
  std::vector<Eigen::Index> order(static_cast<std::size_t>(N));
  for (Eigen::Index k = 0; k < N; ++k) order[static_cast<std::size_t>(k)] = k;
  std::sort(order.begin(), order.end(), [&](Eigen::Index a, Eigen::Index b) { return log.V(j, a) < log.V(j, b); });
  std::vector<double> near;
  // The median output of the sorted rows [from, to), or `none` if there are none.
  const auto median = [&](Eigen::Index from, Eigen::Index to, double none) {
    if (from >= to) return none;
    near.clear();
    for (Eigen::Index q = from; q < to; ++q) near.push_back(log.U(j, order[static_cast<std::size_t>(q)]));
    const auto mid = near.begin() + static_cast<std::ptrdiff_t>(near.size() / 2);
    std::nth_element(near.begin(), mid, near.end());
    return *mid;
  };
  constexpr double kInf = std::numeric_limits<double>::infinity();
  std::vector<std::pair<double, Eigen::Index>> off;  // (distance, transition)
  for (Eigen::Index i = 0; i < N; ++i) {
    const Eigen::Index from = std::max<Eigen::Index>(0, i - kSide), to = std::min(N, i + 1 + kSide);
    const double below = i - from >= kSide / 2 ? median(from, i, -kInf) : -kInf;
    const double above = to - (i + 1) >= kSide / 2 ? median(i + 1, to, kInf) : kInf;
    const Eigen::Index k = order[static_cast<std::size_t>(i)];
    const double u = log.U(j, k);
    off.emplace_back(std::max({0.0, below - u, u - above}), k);
  }
  std::sort(off.begin(), off.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
  const double limit = 3 * off[static_cast<std::size_t>(std::max<Eigen::Index>(10, N / 100) - 1)].first;
  std::size_t standing = 0;
  while (standing < off.size() && off[standing].first > limit && off[standing].first > 0) ++standing;
  if (standing == 0) return "";
  std::vector<Eigen::Index> named;
  for (std::size_t q = 0; q < std::min<std::size_t>(3, standing); ++q) named.push_back(off[q].second);
  std::sort(named.begin(), named.end());
  std::vector<std::string> rows;
  rows.reserve(named.size());
  for (const Eigen::Index k : named)
    rows.push_back(fmt::format("{} (v{} = {:.6g}, u{} = {:.6g})", log.line[static_cast<std::size_t>(k)], j + 1,
                               log.V(j, k), j + 1, log.U(j, k)));
  std::string list;
  for (std::size_t q = 0; q < rows.size(); ++q) list += (q ? ", " : "") + rows[q];
  if (standing > rows.size()) list += fmt::format(" and {} more", standing - rows.size());
  const bool one = rows.size() == 1;
  return fmt::format(
      "; {} {} of {} {} far from the outputs of the rows nearest in v: a glitch of the output reading would "
      "explain it (fix or delete {})",
      one ? "line" : "lines", list, log_name(log), one ? "is" : "are", one ? "that row" : "those rows");
}

// On the exact path: an output that jumps from 0 at a band edge, by more
// than 3 times what the side's slope gives over the step from the last zero
// to the first output (an output sensor that reads 0 below some level, and
// so hides the true edge): a warning's text for each. The slope is that
// from the side's first output to its 5th.
std::vector<std::string> edge_jumps(const DataLog& log, int j, const std::string& which) {
  std::vector<std::string> out;
  for (const double sign : {-1.0, 1.0}) {
    // The side's outputs by distance from the band, and the last zero before them.
    std::vector<std::pair<double, double>> side;  // (sign v, sign u)
    double last_zero = -std::numeric_limits<double>::infinity();
    for (Eigen::Index k = 0; k < log.size(); ++k) {
      const double v = sign * log.V(j, k), u = sign * log.U(j, k);
      if (u > 0) side.emplace_back(v, u);
    }
    if (side.size() < 5) continue;
    std::sort(side.begin(), side.end());
    for (Eigen::Index k = 0; k < log.size(); ++k) {
      const double v = sign * log.V(j, k);
      if (log.U(j, k) == 0 && v < side.front().first) last_zero = std::max(last_zero, v);
    }
    const auto [v1, u1] = side.front();
    const auto [v5, u5] = side[4];
    if (!std::isfinite(last_zero) || !(v5 > v1)) continue;
    const double slope = (u5 - u1) / (v5 - v1);
    if (!(slope > 0) || !(u1 > 3 * slope * (v1 - last_zero))) continue;
    out.push_back(fmt::format(
        "{}: u{} jumps from 0 to {:.4g} at the {} edge of the band (v from {:.6g} to {:.6g}), {:.0f} times what the "
        "side's slope {:.3g} gives over that step: an output sensor that reads 0 below about {:.3g} hides the "
        "band's true edge, which then lies nearer the neutral command (about {:.4g} if the side goes on straight) "
        "than the breakpoint and interval identified",
        which, j + 1, sign * u1, sign < 0 ? "left" : "right", sign * last_zero, sign * v1,
        u1 / (slope * (v1 - last_zero)), slope, u1, sign * (v1 - u1 / slope)));
  }
  return out;
}

}  // namespace

void refuse_degenerate(const DataLog& log) {
  const std::string who = log_name(log);
  for (int i = 0; i < log.n; ++i) {
    const std::string x = "x" + std::to_string(i + 1);
    if (log.X.row(i).minCoeff() == log.X.row(i).maxCoeff())
      throw std::runtime_error(who + ": " + x + " is " + fmt::format("{}", log.X(i, 0)) +
                               " in every row: a constant state cannot identify the model");
    if ((log.Xnext.row(i) - log.X.row(i)).cwiseAbs().maxCoeff() == 0.0)
      throw std::runtime_error(who + ": " + x + "_next equals " + x +
                               " in every row: a state that never changes leaves the model's error undefined");
  }
  for (int j = 0; j < log.m; ++j)
    if (log.V.row(j).minCoeff() == log.V.row(j).maxCoeff())
      throw std::runtime_error(who + ": the command v" + std::to_string(j + 1) +
                               " is constant: the dead-zone cannot be identified from it");
}

IdentifyResult identify_stage(const Config& c, const DataLog& full) {
  if (full.n != c.n || full.m != c.m)
    throw std::runtime_error("data log has n=" + std::to_string(full.n) + " m=" + std::to_string(full.m) +
                             ", the config's plant n=" + std::to_string(c.n) + " m=" + std::to_string(c.m));
  const DataLog log = subsample(full, c.collect_max_transitions);
  refuse_degenerate(log);
  // The monitors' limits come from the model's held-out error: a handful of
  // held-out transitions make it a guess. (The default share of the
  // smallest log, 0.2 of 100, holds out this many.)
  constexpr long long kMinHeldOut = 20;
  const long long held = std::llround(c.identify.holdout * static_cast<double>(log.size()));
  if (held < kMinHeldOut)
    throw std::runtime_error(fmt::format(
        "identify.holdout = {} holds out {} of the {} transitions identification uses; the model's held-out error, "
        "from which the monitors' limits come, needs at least {}: set identify.holdout to at least {:.3g}",
        c.identify.holdout, held, log.size(), kMinHeldOut,
        static_cast<double>(kMinHeldOut) / static_cast<double>(log.size())));
  Progress progress("identify");
  trainer::IdentifyOptions o;
  o.command_min = c.command_min;
  o.command_max = c.command_max;
  o.r_diag = c.R.diagonal();
  o.dead_zone.hidden = c.dead_zone_hidden;
  o.dead_zone.table_points = c.lut_points;
  o.dead_zone.n_star = c.n_star;
  o.dead_zone.init_seed = c.seed + 10;
  o.dead_zone.output_noise = c.identify.output_noise;
  o.dead_zone.edges.confidence = c.identify.confidence;
  o.dead_zone.lm.on_step = [&](int k, int max) { progress.update(fmt::format("dead-zone fit, step {}/{}", k, max)); };
  o.model.hidden = c.model_hidden;
  o.model.holdout_fraction = c.identify.holdout;
  o.model.holdout_block = c.identify.holdout_block;
  o.model.split_seed = c.seed + 20;
  o.model.init_seed = c.seed + 30;
  o.model.run = log.run;
  o.model.chained = log.chained;
  o.model.lm.on_step = [&](int k, int max) { progress.update(fmt::format("model fit, step {}/{}", k, max)); };
  trainer::Identification identification = [&] {
    try {
      return trainer::identify(log.X, log.V, log.U, log.Xnext, o);
    } catch (const std::invalid_argument& e) {
      throw std::runtime_error(std::string("identify: ") + e.what());
    } catch (const std::runtime_error& e) {
      // The trainer's "dead-zone data is not monotone: ... dead-zone channel
      // j ...": where a few rows of that input cause it, name them (of no
      // other input: a glitch there is not what was refused).
      const std::string what = e.what();
      constexpr std::string_view kChannel = "dead-zone channel ";
      const std::size_t at = what.find(kChannel);
      if (what.rfind("dead-zone data is not monotone", 0) != 0 || at == std::string::npos) throw;
      const std::size_t digits = at + kChannel.size();
      std::size_t end = digits;
      while (end < what.size() && end < digits + 6 && std::isdigit(static_cast<unsigned char>(what[end]))) ++end;
      if (end == digits) throw;
      const int j = std::stoi(what.substr(digits, end - digits));
      const std::string hint = j < log.m ? glitch_hint(log, j) : std::string();
      if (hint.empty()) throw;
      throw std::runtime_error(what + hint);
    }
  }();
  // Outputs taken as exact (exact zeros in the band) must be those of one
  // smooth dead-zone: a glitch outside the band is no zero to break that
  // test, and a fit that cannot follow it may still come out monotone. (An
  // output that jumps at a band edge is warned about below, not refused,
  // unless rows stand out as glitches too.)
  std::vector<std::vector<std::string>> jumps(static_cast<std::size_t>(log.m));
  for (int j = 0; j < log.m; ++j) {
    const trainer::DeadZoneIdentification& d = identification.dead_zone[static_cast<std::size_t>(j)];
    if (!d.exact) continue;
    jumps[static_cast<std::size_t>(j)] = edge_jumps(log, j, log_name(full));
    double worst = 0;
    Eigen::Index at = 0;
    for (Eigen::Index k = 0; k < log.size(); ++k) {
      const double miss = std::abs(d.model.output(log.V(j, k)) - log.U(j, k));
      if (miss > worst) {
        worst = miss;
        at = k;
      }
    }
    const double span = log.U.row(j).maxCoeff() - log.U.row(j).minCoeff();
    std::string where = worst <= kExactMiss * span ? std::string() : glitch_hint(log, j);
    if (!(worst <= kExactMiss * span) && (!where.empty() || jumps[static_cast<std::size_t>(j)].empty())) {
      // The rows that stand out, or else the one it misses most.
      if (where.empty())
        where = log.line.empty()
                    ? fmt::format(" (transition {})", at)
                    : fmt::format(" (most at line {}: v{} = {:.6g}, u{} = {:.6g})",
                                  log.line[static_cast<std::size_t>(at)], j + 1, log.V(j, at), j + 1, log.U(j, at));
      throw std::runtime_error(fmt::format(
          "{}: dead-zone {}: its outputs look exact (exact zeros inside the band), but the identified dead-zone "
          "misses them by up to {:.3g}, {:.2g}% of their span: they are not the outputs of one smooth dead-zone{}",
          log_name(log), channel_columns(j), worst, 100 * worst / span, where));
    }
  }
  // Logs that identify but should not be trusted as they are: a warning
  // each, the work goes on.
  const std::string which = log_name(full);
  {
    const trainer::ModelIdentification& mi = identification.model;
    const double share = mi.holdout_rms_total / mi.increment_rms_total;
    const bool floor_known = std::isfinite(mi.noise_floor_total) && mi.noise_floor_total > 0;
    const double over_floor = floor_known ? mi.holdout_rms_total / mi.noise_floor_total : 0;
    if (share > 0.25 && (!floor_known || over_floor > 3))
      warn(
          fmt::format("{}: the model network's held-out error is {:.0f}% of the state's RMS increment{}: glitches "
                      "beyond the 1% the fit leaves out, runs joined with no episode or t column between them, or a "
                      "plant the model cannot fit; a controller learnt from it will be poor",
                      which, 100 * share,
                      floor_known ? fmt::format(" and {:.1f} times the noise floor the log shows", over_floor) : ""));
  }
  // (A per-tick log with such a t has no transitions, and is refused.)
  if (full.info.t_pairs > 0 && 2 * full.info.t_not_rising >= full.info.t_pairs)
    warn(
        fmt::format("{}: t does not rise from one row to the next in {} of {} pairs of rows, and each is a break "
                    "between runs: {} (within a run, t must rise from row to row)",
                    which, full.info.t_not_rising, full.info.t_pairs,
                    full.info.layout == "per_tick"
                        ? "no transition is built across them, so those rows give none"
                        : "those rows are taken as runs of their own, as if drawn independently"));
  for (std::size_t j = 0; j < identification.dead_zone.size(); ++j) {
    const trainer::DeadZoneIdentification& d = identification.dead_zone[j];
    for (const std::string& text : jumps[j]) warn(text);
    if (d.band_mean_se > 0 && std::abs(d.band_mean) > 5 * d.band_mean_se)
      warn(
          fmt::format("{}: u{} averages {:.4g} inside the dead band, {:.0f} standard errors from 0: an offset of the "
                      "output sensor shifts each breakpoint by about -offset / slope; remove it from the log",
                      which, j + 1, d.band_mean, std::abs(d.band_mean) / d.band_mean_se));
  }
  // The largest one-tick change (the spike monitor's limit) over the whole
  // log, without the transitions the model fit left out.
  std::vector<int> lines;
  std::set<Eigen::Index> left_out;
  for (const Eigen::Index k : identification.model.outliers) {
    if (!log.line.empty()) lines.push_back(log.line[static_cast<std::size_t>(k)]);
    left_out.insert(k);
  }
  const std::set<int> left_lines(lines.begin(), lines.end());
  Eigen::VectorXd max_increment = Eigen::VectorXd::Zero(full.n);
  for (Eigen::Index k = 0; k < full.size(); ++k) {
    const bool out = full.line.empty() ? (log.size() == full.size() && left_out.count(k) != 0)
                                       : left_lines.count(full.line[static_cast<std::size_t>(k)]) != 0;
    if (!out) max_increment = max_increment.cwiseMax((full.Xnext.col(k) - full.X.col(k)).cwiseAbs());
  }
  return IdentifyResult{std::move(identification),
                        max_increment,
                        static_cast<long long>(full.size()),
                        static_cast<long long>(log.size()),
                        coverage_of(c, full),
                        data_log_json(full),
                        std::move(lines),
                        {}};
}

DataLog read_log(const Config& c, const std::string& path) {
  // Commands within the limits widened by their span each way: a log may
  // have been played a little beyond the config's limits, but a command
  // reading far beyond them is a glitch, which would stretch the identified
  // dead-zone over a range no command reaches.
  // (Rounded to 1e-9, so that the messages show -6.3, not -6.300000000000001.)
  const Eigen::VectorXd span = c.command_max - c.command_min;
  const auto rounded = [](Eigen::VectorXd x) {
    for (double& e : x) e = std::round(e * 1e9) / 1e9;
    return x;
  };
  return read_datalog(path, c.n, c.m, kMinLogTransitions, c.identify.max_bad_rows,
                      ReadingBounds{c.fault_min, c.fault_max, "the fault envelope (envelope.fault_min/max)",
                                    rounded(c.command_min - span), rounded(c.command_max + span),
                                    "the command limits widened by their span (actuator.command_min/max)"});
}

namespace {

// The first few of a list of log lines, for a report.
json first_lines(const std::vector<int>& lines) {
  constexpr std::size_t kShown = 10;
  return json(
      std::vector<int>(lines.begin(), lines.begin() + static_cast<std::ptrdiff_t>(std::min(kShown, lines.size()))));
}

}  // namespace

json data_log_json(const DataLog& log) {
  const DataLogInfo& i = log.info;
  return json{{"fingerprint", log_fingerprint(log)},
              {"path", i.path},
              {"layout", i.layout},
              {"run_columns", i.run_columns},
              {"rows", i.rows},
              {"rows_skipped", i.skipped},
              {"rows_skipped_examples", i.skipped_examples},
              {"ignored_columns", i.ignored_columns},
              {"runs", i.runs},
              {"chained_transitions", i.chained}};
}

json identify_report(const IdentifyResult& id) {
  json dz = json::array();
  for (const auto& d : id.identification.dead_zone) {
    json e{{"b_l", d.model.b_l()},
           {"b_r", d.model.b_r()},
           {"method", d.exact ? "exact" : "noisy"},
           {"b_l_interval", {d.b_l_bracket[0], d.b_l_bracket[1]}},
           {"b_r_interval", {d.b_r_bracket[0], d.b_r_bracket[1]}},
           {"interval", d.exact             ? "bracket of the samples"
                        : d.output_step > 0 ? "profile likelihood, widened by half the output step over the slope"
                                            : "profile likelihood"},
           {"output_step", d.output_step},
           {"output_noise", d.noise_sigma},
           {"output_noise_estimated", d.noise_estimated},
           {"output_min", d.table.u_min},
           {"output_max", d.table.u_max},
           {"output_rms", d.output_rms},
           {"band_samples", d.band_samples},
           {"positive_samples", d.positive_samples},
           {"negative_samples", d.negative_samples},
           {"fit_iterations", d.fit.iterations}};
    if (!d.exact) {
      e["confidence"] = d.confidence;
      e["band_mean_output"] = d.band_mean;
      e["band_mean_output_se"] = d.band_mean_se;
      e["edge_slopes"] = {d.b_l_slope, d.b_r_slope};
    }
    dz.push_back(std::move(e));
  }
  const auto& mi = id.identification.model;
  const Coverage& cov = id.coverage;
  return json{{"dead_zone", dz},
              {"data",
               {{"log_transitions", id.log_transitions},
                {"used_transitions", id.used_transitions},
                {"subsampled", id.used_transitions < id.log_transitions}}},
              {"model",
               {{"holdout_rms", mi.holdout_rms_total},
                {"increment_rms", mi.increment_rms_total},
                {"holdout_relative", mi.holdout_rms_total / mi.increment_rms_total},
                {"holdout_rms_per_state", vec(mi.holdout_rms)},
                {"holdout_split", mi.holdout_split},
                {"holdout_blocks", mi.holdout_blocks},
                {"noise_floor", number_or_null(mi.noise_floor_total)},
                {"noise_floor_per_state", vec(mi.noise_floor)},
                {"sensor_noise_estimate", vec(mi.sensor_noise)},
                {"noise_pairs", mi.noise_pairs},
                {"holdout_over_noise_floor", number_or_null(mi.holdout_rms_total / mi.noise_floor_total)},
                {"input", id.identification.model_input_identified ? "identified dead-zone output of the logged command"
                                                                   : "logged actuator output"},
                {"train_samples", mi.train_samples},
                {"holdout_samples", mi.holdout_samples},
                {"fit_iterations", mi.fit.iterations},
                {"outliers_left_out", mi.outliers.size()},
                {"outlier_lines", first_lines(id.outlier_lines)}}},
              {"coverage",
               {{"share", cov.share()},
                {"covered_cells", cov.covered_cells()},
                {"cells", cov.total_cells()},
                {"cells_per_state", cov.cells},
                {"min_samples", cov.min_samples},
                {"samples_outside_envelope", cov.outside}}},
              {"data_log", id.data_log}};
}

}  // namespace adp::cli
