// identify: the dead-zone and model networks from a data log, and the
// identification file that carries them to train and export.
#include "pipeline.hpp"

#include <fmt/core.h>

#include <cmath>
#include <stdexcept>
#include <string>

#include "artifacts.hpp"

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

}  // namespace

IdentifyResult identify_stage(const Config& c, const DataLog& log) {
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
  o.dead_zone.output_noise = c.identify.output_noise;
  o.dead_zone.edges.confidence = c.identify.confidence;
  o.model.hidden = c.model_hidden;
  o.model.holdout_fraction = c.identify.holdout;
  o.model.holdout_block = c.identify.holdout_block;
  o.model.split_seed = c.seed + 20;
  o.model.init_seed = c.seed + 30;
  o.model.run = log.run;
  o.model.chained = log.chained;
  IdentifyResult out{trainer::identify(log.X, log.V, log.U, log.Xnext, o), VectorXd(), coverage_of(c, log),
                     data_log_json(log.info)};
  out.max_increment = (log.Xnext - log.X).cwiseAbs().rowwise().maxCoeff();
  return out;
}

DataLog read_log(const Config& c, const std::string& path) {
  return read_datalog(path, c.n, c.m, kMinLogTransitions, c.identify.max_bad_rows);
}

json data_log_json(const DataLogInfo& i) {
  return json{{"path", i.path},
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
           {"interval", d.exact ? "bracket of the samples" : "profile likelihood"},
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
                {"fit_iterations", mi.fit.iterations}}},
              {"coverage",
               {{"share", cov.share()},
                {"covered_cells", cov.covered_cells()},
                {"cells", cov.total_cells()},
                {"cells_per_state", cov.cells},
                {"min_samples", cov.min_samples},
                {"samples_outside_envelope", cov.outside}}},
              {"data_log", id.data_log}};
}

json identified_to_json(const IdentifyResult& id) {
  json j = identification_to_json(id.identification);
  j["max_increment"] = std::vector<double>(id.max_increment.data(), id.max_increment.data() + id.max_increment.size());
  j["coverage"] = coverage_to_json(id.coverage);
  j["data_log"] = id.data_log;
  return j;
}

IdentifyResult identified_from_json(const json& j, const Config& c) {
  try {
    IdentifyResult out{identification_from_json(j), VectorXd(), Coverage(), j.value("data_log", json::object())};
    if (j.contains("coverage")) out.coverage = coverage_from_json(j.at("coverage"));
    if (out.coverage.known() && out.coverage.n != c.n)
      throw std::runtime_error("identification's coverage has " + std::to_string(out.coverage.n) + " states, the config " +
                               std::to_string(c.n));
    const auto mi = j.at("max_increment").get<std::vector<double>>();
    out.max_increment = Eigen::Map<const VectorXd>(mi.data(), static_cast<Eigen::Index>(mi.size()));
    if (out.identification.model.net.n() != c.n || out.identification.model.net.m() != c.m ||
        static_cast<int>(out.identification.dead_zone.size()) != c.m || out.max_increment.size() != c.n)
      throw std::runtime_error("identification does not match the config's plant dimensions");
    return out;
  } catch (const json::exception& e) {
    throw std::runtime_error(std::string("malformed identification: ") + e.what());
  }
}

}  // namespace adp::cli
