// dead_zone.json: the identified and the true dead-zone of each input, as
// curves the figures draw (plot.py computes none of them).
#include "pipeline.hpp"

#include <vector>

namespace adp::cli {

json dead_zone_curves(const Config& c, const IdentifyResult& id, int points) {
  json channels = json::array();
  const auto& identified = id.identification.dead_zone;
  for (std::size_t j = 0; j < identified.size(); ++j) {
    const auto& d = identified[j];
    const sim::DeadZone& truth = c.dead_zone[j];
    const double lo = d.model.command_min(), hi = d.model.command_max();
    std::vector<double> v(static_cast<std::size_t>(points)), u(v.size());
    for (int i = 0; i < points; ++i) {
      v[static_cast<std::size_t>(i)] = lo + (hi - lo) * i / (points - 1);
      u[static_cast<std::size_t>(i)] = truth.output(v[static_cast<std::size_t>(i)]);
    }
    json sides = json::object();
    for (const bool positive : {true, false}) {
      const Eigen::VectorXd& vt = positive ? d.table.v_pos : d.table.v_neg;
      std::vector<double> nodes_v(vt.data(), vt.data() + vt.size()), nodes_u, true_u;
      for (int i = 0; i < d.table.points(); ++i) {
        nodes_u.push_back(d.table.node_output(i, positive));
        true_u.push_back(truth.output(nodes_v[static_cast<std::size_t>(i)]));
      }
      sides[positive ? "positive" : "negative"] = json{{"v", nodes_v}, {"u", nodes_u}, {"true_u", true_u}};
    }
    channels.push_back(json{{"command_min", lo},
                            {"command_max", hi},
                            {"true", {{"b_l", truth.b_l}, {"b_r", truth.b_r}, {"v", v}, {"u", u}}},
                            {"identified",
                             {{"b_l", d.model.b_l()},
                              {"b_r", d.model.b_r()},
                              {"b_l_bracket", {d.b_l_bracket[0], d.b_l_bracket[1]}},
                              {"b_r_bracket", {d.b_r_bracket[0], d.b_r_bracket[1]}},
                              {"table", sides}}}});
  }
  return json{{"scenario", c.name}, {"channels", channels}};
}

}  // namespace adp::cli
