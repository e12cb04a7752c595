#include "artifacts.hpp"

#include <cmath>
#include <fstream>
#include <limits>
#include <stdexcept>

#include "datalog.hpp"

namespace adp::cli {

namespace {

json vec(const Eigen::VectorXd& v) { return std::vector<double>(v.data(), v.data() + v.size()); }

Eigen::VectorXd vec_from(const json& j) {
  const std::vector<double> v = j.get<std::vector<double>>();
  return Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
}

// Vectors and numbers that may be unknown (NaN): null in JSON.
json maybe(double x) { return std::isfinite(x) ? json(x) : json(nullptr); }
json maybe_vec(const Eigen::VectorXd& v) {
  json a = json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) a.push_back(maybe(v(i)));
  return a;
}
double maybe_from(const json& j) { return j.is_null() ? std::numeric_limits<double>::quiet_NaN() : j.get<double>(); }
Eigen::VectorXd maybe_vec_from(const json& j) {
  Eigen::VectorXd v(static_cast<Eigen::Index>(j.size()));
  for (std::size_t i = 0; i < j.size(); ++i) v(static_cast<Eigen::Index>(i)) = maybe_from(j[i]);
  return v;
}

json fit_json(const trainer::FitReport& f) {
  return json{{"iterations", f.iterations},          {"initial_train_rms", f.initial_train_rms},
              {"train_rms", f.train_rms},            {"holdout_rms", f.holdout_rms},
              {"stop", trainer::to_string(f.stop)}};
}

trainer::FitReport fit_from(const json& j) {
  trainer::FitReport f;
  f.iterations = j.at("iterations").get<int>();
  f.initial_train_rms = j.at("initial_train_rms").get<double>();
  f.train_rms = j.at("train_rms").get<double>();
  f.holdout_rms = j.at("holdout_rms").get<double>();
  return f;
}

json table_json(const trainer::InverseTableData& t) {
  return json{{"u_min", t.u_min},      {"u_max", t.u_max},      {"r_diag", t.r_diag}, {"v_pos", vec(t.v_pos)},
              {"v_neg", vec(t.v_neg)}, {"w_pos", vec(t.w_pos)}, {"w_neg", vec(t.w_neg)}};
}

trainer::InverseTableData table_from(const json& j) {
  trainer::InverseTableData t;
  t.u_min = j.at("u_min").get<double>();
  t.u_max = j.at("u_max").get<double>();
  t.r_diag = j.at("r_diag").get<double>();
  t.v_pos = vec_from(j.at("v_pos"));
  t.v_neg = vec_from(j.at("v_neg"));
  t.w_pos = vec_from(j.at("w_pos"));
  t.w_neg = vec_from(j.at("w_neg"));
  return t;
}

}  // namespace

json to_json(const trainer::Network& net) {
  return json{{"in", net.in()},
              {"hidden", net.hidden()},
              {"out", net.out()},
              {"output_activation", trainer::to_string(net.output_activation())},
              {"params", vec(net.params())}};
}

trainer::Network mlp_from_json(const json& j) {
  trainer::Network net(j.at("in").get<int>(), j.at("hidden").get<int>(), j.at("out").get<int>(),
                   trainer::parse_activation(j.at("output_activation").get<std::string>()));
  net.set_params(vec_from(j.at("params")));
  return net;
}

json identification_to_json(const trainer::Identification& id) {
  json dz = json::array();
  for (const auto& d : id.dead_zone) {
    const auto& mdl = d.model;
    dz.push_back(json{{"gain_network", to_json(mdl.gain_network())},
                      {"v_offset", mdl.v_offset()},
                      {"v_scale", mdl.v_scale()},
                      {"g_offset", mdl.g_offset()},
                      {"g_scale", mdl.g_scale()},
                      {"b_l", mdl.b_l()},
                      {"b_r", mdl.b_r()},
                      {"command_min", mdl.command_min()},
                      {"command_max", mdl.command_max()},
                      {"output_min", mdl.output_min()},
                      {"output_max", mdl.output_max()},
                      {"b_l_bracket", {d.b_l_bracket[0], d.b_l_bracket[1]}},
                      {"b_r_bracket", {d.b_r_bracket[0], d.b_r_bracket[1]}},
                      {"band_samples", d.band_samples},
                      {"positive_samples", d.positive_samples},
                      {"negative_samples", d.negative_samples},
                      {"output_rms", d.output_rms},
                      {"exact", d.exact},
                      {"noise_sigma", d.noise_sigma},
                      {"noise_estimated", d.noise_estimated},
                      {"confidence", d.confidence},
                      {"band_mean", d.band_mean},
                      {"band_mean_se", d.band_mean_se},
                      {"edge_slopes", {d.b_l_slope, d.b_r_slope}},
                      {"fit", fit_json(d.fit)},
                      {"table", table_json(d.table)}});
  }
  const auto& mi = id.model;
  const auto& mn = mi.net;
  json model{{"network", to_json(mn.network())},
             {"m", mn.m()},
             {"in_offset", vec(mn.in_offset())},
             {"in_scale", vec(mn.in_scale())},
             {"out_offset", vec(mn.out_offset())},
             {"out_scale", vec(mn.out_scale())},
             {"fit", fit_json(mi.fit)},
             {"train_samples", mi.train_samples},
             {"holdout_samples", mi.holdout_samples},
             {"holdout_rms", vec(mi.holdout_rms)},
             {"increment_rms", vec(mi.increment_rms)},
             {"holdout_rms_total", mi.holdout_rms_total},
             {"increment_rms_total", mi.increment_rms_total},
             {"holdout_relative", mi.holdout_rms_total / mi.increment_rms_total},
             {"holdout_split", mi.holdout_split},
             {"holdout_blocks", mi.holdout_blocks},
             {"sensor_noise", maybe_vec(mi.sensor_noise)},
             {"noise_floor", maybe_vec(mi.noise_floor)},
             {"noise_floor_total", maybe(mi.noise_floor_total)},
             {"noise_pairs", mi.noise_pairs}};
  return json{{"dead_zone", dz}, {"model", model}, {"model_input_identified", id.model_input_identified}};
}

trainer::Identification identification_from_json(const json& j) {
  std::vector<trainer::DeadZoneIdentification> dzs;
  for (const auto& d : j.at("dead_zone")) {
    trainer::DeadZoneModel mdl(mlp_from_json(d.at("gain_network")), d.at("v_offset").get<double>(),
                               d.at("v_scale").get<double>(), d.at("g_offset").get<double>(),
                               d.at("g_scale").get<double>(), d.at("b_l").get<double>(), d.at("b_r").get<double>(),
                               d.at("command_min").get<double>(), d.at("command_max").get<double>());
    trainer::DeadZoneIdentification di{mdl, table_from(d.at("table")), fit_from(d.at("fit")), {}, {}, 0, 0, 0, 0.0};
    di.b_l_bracket[0] = d.at("b_l_bracket")[0].get<double>();
    di.b_l_bracket[1] = d.at("b_l_bracket")[1].get<double>();
    di.b_r_bracket[0] = d.at("b_r_bracket")[0].get<double>();
    di.b_r_bracket[1] = d.at("b_r_bracket")[1].get<double>();
    di.band_samples = d.at("band_samples").get<Eigen::Index>();
    di.positive_samples = d.at("positive_samples").get<Eigen::Index>();
    di.negative_samples = d.at("negative_samples").get<Eigen::Index>();
    di.output_rms = d.at("output_rms").get<double>();
    di.exact = d.at("exact").get<bool>();
    di.noise_sigma = d.at("noise_sigma").get<double>();
    di.noise_estimated = d.at("noise_estimated").get<bool>();
    di.confidence = d.at("confidence").get<double>();
    di.band_mean = d.at("band_mean").get<double>();
    di.band_mean_se = d.at("band_mean_se").get<double>();
    di.b_l_slope = d.at("edge_slopes").at(0).get<double>();
    di.b_r_slope = d.at("edge_slopes").at(1).get<double>();
    dzs.push_back(std::move(di));
  }
  const json& mj = j.at("model");
  trainer::ModelNet mn(mlp_from_json(mj.at("network")), mj.at("m").get<int>(), vec_from(mj.at("in_offset")),
                       vec_from(mj.at("in_scale")), vec_from(mj.at("out_offset")), vec_from(mj.at("out_scale")));
  trainer::ModelIdentification mi{mn,
                                  fit_from(mj.at("fit")),
                                  mj.at("train_samples").get<Eigen::Index>(),
                                  mj.at("holdout_samples").get<Eigen::Index>(),
                                  vec_from(mj.at("holdout_rms")),
                                  vec_from(mj.at("increment_rms")),
                                  mj.at("holdout_rms_total").get<double>(),
                                  mj.at("increment_rms_total").get<double>(),
                                  mj.at("holdout_split").get<std::string>(),
                                  mj.at("holdout_blocks").get<Eigen::Index>(),
                                  maybe_vec_from(mj.at("sensor_noise")),
                                  maybe_vec_from(mj.at("noise_floor")),
                                  maybe_from(mj.at("noise_floor_total")),
                                  mj.at("noise_pairs").get<Eigen::Index>()};
  return trainer::Identification{std::move(dzs), std::move(mi), j.at("model_input_identified").get<bool>()};
}

json hdp_to_json(const hdp::Result& r) {
  json hist = json::array();
  for (const auto& it : r.history)
    hist.push_back(json{{"i", it.i},
                        {"value_x0", it.value_x0},
                        {"nondecreasing", it.nondecreasing},
                        {"bellman_residual", it.bellman_residual},
                        {"bellman_relative", it.bellman_relative},
                        {"policy_change", it.policy_change},
                        {"critic_fit_rms", it.critic_fit_rms},
                        {"action_fit_rms", it.action_fit_rms},
                        {"critic_scale", it.critic_scale},
                        {"fixed_point_max_steps", it.fixed_point_max_steps},
                        {"seconds", it.seconds}});
  return json{{"critic", to_json(r.critic)},
              {"critic_scale", r.critic_scale},
              {"critic_offset", r.critic_offset},
              {"action", to_json(r.action)},
              {"action_out_offset", vec(r.action_out_offset)},
              {"action_out_scale", vec(r.action_out_scale)},
              {"iterations", r.iterations},
              {"stop_reason", r.stop_reason},
              {"history", hist}};
}

hdp::Result hdp_from_json(const json& j) {
  hdp::Result r;
  r.critic = mlp_from_json(j.at("critic"));
  r.critic_scale = j.at("critic_scale").get<double>();
  r.critic_offset = j.at("critic_offset").get<double>();
  r.action = mlp_from_json(j.at("action"));
  r.action_out_offset = vec_from(j.at("action_out_offset"));
  r.action_out_scale = vec_from(j.at("action_out_scale"));
  r.iterations = j.at("iterations").get<int>();
  r.stop_reason = j.at("stop_reason").get<std::string>();
  for (const auto& h : j.at("history")) {
    hdp::Iteration it;
    it.i = h.at("i").get<int>();
    it.value_x0 = h.at("value_x0").get<double>();
    it.nondecreasing = h.at("nondecreasing").get<bool>();
    it.bellman_residual = h.at("bellman_residual").get<double>();
    it.bellman_relative = h.at("bellman_relative").get<double>();
    it.policy_change = h.at("policy_change").get<double>();
    it.critic_fit_rms = h.at("critic_fit_rms").get<double>();
    it.action_fit_rms = h.at("action_fit_rms").get<double>();
    it.critic_scale = h.at("critic_scale").get<double>();
    it.fixed_point_max_steps = h.at("fixed_point_max_steps").get<int>();
    it.seconds = h.at("seconds").get<double>();
    r.history.push_back(it);
  }
  return r;
}

json read_json(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open");
  try {
    return json::parse(in);
  } catch (const json::exception& e) {
    throw std::runtime_error(path + ": malformed JSON: " + e.what());
  }
}

void write_json(const std::string& path, const json& j) { write_text_atomic(path, j.dump(2) + "\n"); }

hdp::IdentifiedPlant hdp_problem(const trainer::Identification& id) {
  hdp::IdentifiedPlant p;
  const auto& model = id.model.net;
  p.n = model.n();
  p.m = model.m();
  // Shared copies keep the functions valid after `id` goes away.
  auto mdl = std::make_shared<trainer::ModelNet>(model);
  p.model = [mdl](const Eigen::VectorXd& x, const Eigen::VectorXd& u, Eigen::MatrixXd* dfdu) {
    if (dfdu != nullptr) *dfdu = mdl->jacobian_u(x, u);
    return mdl->predict(x, u);
  };
  p.command_min.resize(p.m);
  p.command_max.resize(p.m);
  p.output_min.resize(p.m);
  p.output_max.resize(p.m);
  for (int j = 0; j < p.m; ++j) {
    const auto& d = id.dead_zone[static_cast<std::size_t>(j)];
    auto dz = std::make_shared<trainer::DeadZoneModel>(d.model);
    auto table = std::make_shared<trainer::InverseTableData>(d.table);
    p.dead_zone.push_back([dz](double v) { return dz->output(v); });
    p.inverse.push_back([table](double u) { return table->command(u); });
    p.command_min(j) = d.model.command_min();
    p.command_max(j) = d.model.command_max();
    p.output_min(j) = d.table.u_min;
    p.output_max(j) = d.table.u_max;
  }
  return p;
}

}  // namespace adp::cli
