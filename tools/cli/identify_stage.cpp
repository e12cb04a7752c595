// identify: the dead-zone and model networks from a data log, and the
// identification file that carries them to train and export.
#include "pipeline.hpp"

#include <fmt/core.h>

#include <stdexcept>
#include <string>

#include "artifacts.hpp"

namespace adp::cli {

using Eigen::MatrixXd;
using Eigen::VectorXd;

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
  o.model.hidden = c.model_hidden;
  o.model.holdout_fraction = c.collect_holdout;
  o.model.split_seed = c.seed + 20;
  o.model.init_seed = c.seed + 30;
  IdentifyResult out{trainer::identify(log.X, log.V, log.U, log.Xnext, o), VectorXd()};
  out.max_increment = (log.Xnext - log.X).cwiseAbs().rowwise().maxCoeff();
  return out;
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
              {"model",
               {{"holdout_rms", mi.holdout_rms_total},
                {"increment_rms", mi.increment_rms_total},
                {"holdout_relative", mi.holdout_rms_total / mi.increment_rms_total},
                {"train_samples", mi.train_samples},
                {"holdout_samples", mi.holdout_samples},
                {"fit_iterations", mi.fit.iterations}}}};
}

json identified_to_json(const IdentifyResult& id) {
  json j = identification_to_json(id.identification);
  j["max_increment"] = std::vector<double>(id.max_increment.data(), id.max_increment.data() + id.max_increment.size());
  return j;
}

IdentifyResult identified_from_json(const json& j, const Config& c) {
  try {
    IdentifyResult out{identification_from_json(j), VectorXd()};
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
