// identify: the dead-zone and model networks from a data log.
#include "pipeline.hpp"

#include <fmt/core.h>

#include <stdexcept>
#include <string>

#include "resources.hpp"

namespace adp::cli {

using Eigen::MatrixXd;
using Eigen::VectorXd;

void refuse_degenerate(const DataLog& log) {
  for (int i = 0; i < log.n; ++i) {
    const std::string x = "x" + std::to_string(i + 1);
    if (log.X.row(i).minCoeff() == log.X.row(i).maxCoeff())
      throw std::runtime_error("data log: " + x + " is " + fmt::format("{}", log.X(i, 0)) +
                               " in every row: a constant state cannot identify the model");
    if ((log.Xnext.row(i) - log.X.row(i)).cwiseAbs().maxCoeff() == 0.0)
      throw std::runtime_error("data log: " + x + "_next equals " + x +
                               " in every row: a state that never changes leaves the model's error undefined");
  }
  for (int j = 0; j < log.m; ++j)
    if (log.V.row(j).minCoeff() == log.V.row(j).maxCoeff())
      throw std::runtime_error("data log: the command v" + std::to_string(j + 1) +
                               " is constant: the dead-zone cannot be identified from it");
}

IdentifyResult identify_stage(const Config& c, const DataLog& full) {
  if (full.n != c.n || full.m != c.m)
    throw std::runtime_error("data log has n=" + std::to_string(full.n) + " m=" + std::to_string(full.m) +
                             ", the config's plant n=" + std::to_string(c.n) + " m=" + std::to_string(c.m));
  const DataLog log = subsample(full, c.collect_max_transitions);
  refuse_degenerate(log);
  Progress progress("identify");
  trainer::IdentifyOptions o;
  o.command_min = c.command_min;
  o.command_max = c.command_max;
  o.r_diag = c.R.diagonal();
  o.dead_zone.hidden = c.dead_zone_hidden;
  o.dead_zone.table_points = c.lut_points;
  o.dead_zone.n_star = c.n_star;
  o.dead_zone.init_seed = c.seed + 10;
  o.dead_zone.lm.on_step = [&](int k, int max) { progress.update(fmt::format("dead-zone fit, step {}/{}", k, max)); };
  o.model.hidden = c.model_hidden;
  o.model.holdout_fraction = c.collect_holdout;
  o.model.split_seed = c.seed + 20;
  o.model.init_seed = c.seed + 30;
  o.model.lm.on_step = [&](int k, int max) { progress.update(fmt::format("model fit, step {}/{}", k, max)); };
  trainer::Identification identification = [&] {
    try {
      return trainer::identify(log.X, log.V, log.U, log.Xnext, o);
    } catch (const std::invalid_argument& e) {
      throw std::runtime_error(std::string("identify: ") + e.what());
    }
  }();
  return IdentifyResult{std::move(identification), (full.Xnext - full.X).cwiseAbs().rowwise().maxCoeff(),
                        static_cast<long long>(full.size()), static_cast<long long>(log.size())};
}

json identify_report(const IdentifyResult& id) {
  json dz = json::array();
  for (const auto& d : id.identification.dead_zone)
    dz.push_back(json{{"b_l", d.model.b_l()},
                      {"b_r", d.model.b_r()},
                      {"output_min", d.table.u_min},
                      {"output_max", d.table.u_max},
                      {"output_rms", d.output_rms},
                      {"fit_iterations", d.fit.iterations}});
  const auto& mi = id.identification.model;
  return json{{"dead_zone", dz},
              {"data",
               {{"log_transitions", id.log_transitions},
                {"used_transitions", id.used_transitions},
                {"subsampled", id.used_transitions < id.log_transitions}}},
              {"model",
               {{"holdout_rms", mi.holdout_rms_total},
                {"increment_rms", mi.increment_rms_total},
                {"holdout_relative", mi.holdout_rms_total / mi.increment_rms_total},
                {"train_samples", mi.train_samples},
                {"holdout_samples", mi.holdout_samples},
                {"fit_iterations", mi.fit.iterations}}}};
}

}  // namespace adp::cli
