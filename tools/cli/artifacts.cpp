#include "artifacts.hpp"

#include <cmath>
#include <filesystem>
#include <limits>
#include <memory>
#include <stdexcept>

#include "adp/files/files.hpp"
#include "blob_io.hpp"
#include "config.hpp"
#include "pipeline.hpp"
#include "provenance.hpp"
#include "resources.hpp"
#include "shapes.hpp"
#include "text.hpp"

namespace adp::cli {

namespace {

constexpr int kMaxHidden = 4096;
constexpr long long kMaxCount = 1LL << 40;

json vec(const Eigen::VectorXd& v) { return std::vector<double>(v.data(), v.data() + v.size()); }

// Runs f, turning the trainer's own refusals of inconsistent values into
// errors naming the file and the key.
template <class F>
auto checked(const JsonIn& at, F&& f) -> decltype(f()) {
  try {
    return f();
  } catch (const std::invalid_argument& e) {
    at.fail(e.what());
  }
}

// Vectors and numbers that may be unknown (NaN): null in JSON.
json maybe(double x) { return std::isfinite(x) ? json(x) : json(nullptr); }
json maybe_vec(const Eigen::VectorXd& v) {
  json a = json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) a.push_back(maybe(v(i)));
  return a;
}
double maybe_from(const JsonIn& j) { return j.is_null() ? std::numeric_limits<double>::quiet_NaN() : j.number(); }
// `count` entries (or none, nothing measured, where may_be_empty).
Eigen::VectorXd maybe_vec_from(const JsonIn& j, Eigen::Index count, bool may_be_empty = true) {
  const std::size_t size = j.size();
  if ((size != 0 || !may_be_empty) && size != static_cast<std::size_t>(count))
    j.fail("expected " + std::to_string(count) + " entries, found " + std::to_string(size));
  Eigen::VectorXd v(static_cast<Eigen::Index>(size));
  for (std::size_t i = 0; i < size; ++i) v(static_cast<Eigen::Index>(i)) = maybe_from(j[i]);
  return v;
}

json fit_json(const trainer::FitReport& f) {
  return json{{"iterations", f.iterations},
              {"initial_train_rms", f.initial_train_rms},
              {"train_rms", f.train_rms},
              {"holdout_rms", f.holdout_rms},
              {"stop", trainer::to_string(f.stop)}};
}

trainer::FitReport fit_from(const JsonIn& j) {
  trainer::FitReport f;
  f.iterations = j["iterations"].integer_int(0, 1000000000);
  f.initial_train_rms = j["initial_train_rms"].number();
  f.train_rms = j["train_rms"].number();
  f.holdout_rms = j["holdout_rms"].number();
  return f;
}

json table_json(const trainer::InverseTableData& t) {
  return json{{"u_min", t.u_min},      {"u_max", t.u_max},      {"r_diag", t.r_diag},   {"v_pos", vec(t.v_pos)},
              {"v_neg", vec(t.v_neg)}, {"w_pos", vec(t.w_pos)}, {"w_neg", vec(t.w_neg)}};
}

// points: the config's networks.lut_points, which every table must have.
trainer::InverseTableData table_from(const JsonIn& j, int points) {
  trainer::InverseTableData t;
  t.u_min = j["u_min"].number();
  t.u_max = j["u_max"].number();
  if (!(t.u_min < 0.0 && t.u_max > 0.0)) j["u_min"].fail("the table needs u_min < 0 < u_max");
  t.r_diag = j["r_diag"].number();
  if (!(t.r_diag > 0.0)) j["r_diag"].fail("must be positive");
  const auto L = static_cast<Eigen::Index>(points);
  t.v_pos = j["v_pos"].vector(L);
  t.v_neg = j["v_neg"].vector(L);
  t.w_pos = j["w_pos"].vector(L);
  t.w_neg = j["w_neg"].vector(L);
  // As the firmware's reader holds them (blob_reader.hpp): commands rising
  // (falling) strictly away from the band, W from 0 and never falling.
  if (!(t.v_neg(0) <= 0.0 && t.v_pos(0) >= 0.0))
    j["v_pos"].fail("the table must start at the band: v_neg[0] <= 0 <= v_pos[0]");
  if (!(t.w_pos(0) == 0.0 && t.w_neg(0) == 0.0)) j["w_pos"].fail("W must start at 0 (w_pos[0] = w_neg[0] = 0)");
  for (Eigen::Index i = 1; i < L; ++i) {
    if (!(t.v_pos(i) > t.v_pos(i - 1))) j["v_pos"].fail("must rise strictly (entry " + std::to_string(i) + ")");
    if (!(t.v_neg(i) < t.v_neg(i - 1))) j["v_neg"].fail("must fall strictly (entry " + std::to_string(i) + ")");
    if (!(t.w_pos(i) >= t.w_pos(i - 1))) j["w_pos"].fail("must not fall (entry " + std::to_string(i) + ")");
    if (!(t.w_neg(i) >= t.w_neg(i - 1))) j["w_neg"].fail("must not fall (entry " + std::to_string(i) + ")");
  }
  return t;
}

std::string dims(int n, int m) { return "n=" + std::to_string(n) + " m=" + std::to_string(m); }

}  // namespace

json to_json(const trainer::Network& net) {
  return json{{"in", net.in()},
              {"hidden", net.hidden()},
              {"out", net.out()},
              {"output_activation", trainer::to_string(net.output_activation())},
              {"params", vec(net.params())}};
}

trainer::Network mlp_from_json(const JsonIn& j, int in, int out, trainer::Activation activation) {
  if (j["in"].integer(1, 1 << 16) != in) j["in"].fail("expected " + std::to_string(in) + " inputs");
  if (j["out"].integer(1, 1 << 16) != out) j["out"].fail("expected " + std::to_string(out) + " outputs");
  const int hidden = j["hidden"].integer_int(1, kMaxHidden);
  const std::string act = j["output_activation"].string();
  if (act != trainer::to_string(activation))
    j["output_activation"].fail("'" + act + "', expected '" + trainer::to_string(activation) + "'");
  trainer::Network net(in, hidden, out, activation);
  net.set_params(j["params"].vector(net.parameter_count()));
  return net;
}

json identified_to_json(const IdentifyResult& id) {
  json dz = json::array();
  for (const auto& d : id.identification.dead_zone) {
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
  const auto& mi = id.identification.model;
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
  return json{{"dead_zone", dz},
              {"model", model},
              {"model_input_identified", id.identification.model_input_identified},
              {"max_increment", vec(id.max_increment)},
              {"data", {{"log_transitions", id.log_transitions}, {"used_transitions", id.used_transitions}}},
              {"coverage", coverage_to_json(id.coverage)},
              {"data_log", id.data_log}};
}

namespace {

// A fingerprint field an artifact holds: 16 lower-case hex digits. One of
// another form would turn the check it serves off, so it is refused; with
// force, a warning, and taken as absent ("").
std::string fingerprint_field(const JsonIn& f, bool force) {
  const json& v = f.raw();
  std::string text = v.is_string() ? v.get<std::string>() : std::string();
  if (is_fingerprint(text)) return text;
  const std::string what = "must be 16 hex digits (a fingerprint adp wrote)";
  if (!force) f.fail(what + "; pass --force to use the file without it");
  warn(f.file() + ": " + f.where() + ": " + what + "; used without it (--force)");
  return "";
}

}  // namespace

IdentifyResult identified_from_json(const JsonIn& j, const Config& c) {
  const int n = c.n, m = c.m;
  const JsonIn dzs = j["dead_zone"];
  if (dzs.size() != static_cast<std::size_t>(m))
    dzs.fail("has " + std::to_string(dzs.size()) + " channels, the config's plant has " + std::to_string(m) +
             " inputs");
  std::vector<trainer::DeadZoneIdentification> out_dz;
  for (std::size_t k = 0; k < dzs.size(); ++k) {
    const JsonIn d = dzs[k];
    trainer::Network gain = mlp_from_json(d["gain_network"], 1, 1, trainer::Activation::Identity);
    const double v_offset = d["v_offset"].number(), v_scale = d["v_scale"].number(), g_offset = d["g_offset"].number(),
                 g_scale = d["g_scale"].number(), b_l = d["b_l"].number(), b_r = d["b_r"].number(),
                 vmin = d["command_min"].number(), vmax = d["command_max"].number();
    trainer::DeadZoneModel mdl = checked(d, [&] {
      return trainer::DeadZoneModel(std::move(gain), v_offset, v_scale, g_offset, g_scale, b_l, b_r, vmin, vmax);
    });
    trainer::InverseTableData table = table_from(d["table"], c.lut_points);
    trainer::DeadZoneIdentification di{mdl, table, fit_from(d["fit"]), {}, {}, 0, 0, 0, 0.0};
    const Eigen::VectorXd bl = d["b_l_bracket"].vector(2), br = d["b_r_bracket"].vector(2);
    di.b_l_bracket[0] = bl(0);
    di.b_l_bracket[1] = bl(1);
    di.b_r_bracket[0] = br(0);
    di.b_r_bracket[1] = br(1);
    di.band_samples = d["band_samples"].integer(0, kMaxCount);
    di.positive_samples = d["positive_samples"].integer(0, kMaxCount);
    di.negative_samples = d["negative_samples"].integer(0, kMaxCount);
    di.output_rms = d["output_rms"].number();
    di.exact = d["exact"].boolean();
    di.noise_sigma = d["noise_sigma"].number(0.0, 1e300);
    di.noise_estimated = d["noise_estimated"].boolean();
    di.confidence = d["confidence"].number(0.0, 1.0);
    di.band_mean = maybe_from(d["band_mean"]);
    di.band_mean_se = maybe_from(d["band_mean_se"]);
    const Eigen::VectorXd slopes = maybe_vec_from(d["edge_slopes"], 2, false);
    di.b_l_slope = slopes(0);
    di.b_r_slope = slopes(1);
    out_dz.push_back(std::move(di));
  }
  const JsonIn mj = j["model"];
  if (mj["m"].integer(0, 1 << 16) != m)
    mj["m"].fail("the identification has other inputs than the config's plant (" + dims(n, m) + ")");
  const JsonIn net = mj["network"];
  if (net["in"].integer(1, 1 << 16) != n + m || net["out"].integer(1, 1 << 16) != n)
    net.fail("the model network does not match the config's plant (" + dims(n, m) + ")");
  trainer::Network model_net = mlp_from_json(net, n + m, n, trainer::Activation::Identity);
  const Eigen::VectorXd in_offset = mj["in_offset"].vector(n + m), in_scale = mj["in_scale"].vector(n + m),
                        out_offset = mj["out_offset"].vector(n), out_scale = mj["out_scale"].vector(n);
  trainer::ModelNet mn = checked(mj, [&] {
    return trainer::ModelNet(std::move(model_net), m, in_offset, in_scale, out_offset, out_scale);
  });
  trainer::ModelIdentification mi{mn,
                                  fit_from(mj["fit"]),
                                  mj["train_samples"].integer(0, kMaxCount),
                                  mj["holdout_samples"].integer(0, kMaxCount),
                                  mj["holdout_rms"].vector(n),
                                  mj["increment_rms"].vector(n),
                                  mj["holdout_rms_total"].number(),
                                  mj["increment_rms_total"].number(),
                                  mj["holdout_split"].string(),
                                  mj["holdout_blocks"].integer(0, kMaxCount),
                                  maybe_vec_from(mj["sensor_noise"], n),
                                  maybe_vec_from(mj["noise_floor"], n),
                                  maybe_from(mj["noise_floor_total"]),
                                  mj["noise_pairs"].integer(0, kMaxCount),
                                  {}};
  if (!(mi.holdout_rms.minCoeff() >= 0.0)) mj["holdout_rms"].fail("must not be negative");
  IdentifyResult out{trainer::Identification{std::move(out_dz), std::move(mi), j["model_input_identified"].boolean()},
                     j["max_increment"].vector(n),
                     0,
                     0,
                     Coverage(),
                     json::object(),
                     {},
                     {}};
  if (!(out.max_increment.minCoeff() >= 0.0)) j["max_increment"].fail("must not be negative");
  if (j.has("data")) {
    out.log_transitions = j["data"]["log_transitions"].integer(0, kMaxCount);
    out.used_transitions = j["data"]["used_transitions"].integer(0, kMaxCount);
  }
  if (j.has("coverage")) out.coverage = coverage_from_json(j["coverage"], n);
  if (j.has("data_log")) {
    if (!j["data_log"].raw().is_object()) j["data_log"].fail("must be an object");
    out.data_log = j["data_log"].raw();
  }
  return out;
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

hdp::Result hdp_from_json(const JsonIn& j, const Config& c) {
  hdp::Result r;
  r.critic = mlp_from_json(j["critic"], c.n, 1, trainer::Activation::Logistic);
  r.critic_scale = j["critic_scale"].number();
  if (!(r.critic_scale > 0.0)) j["critic_scale"].fail("must be positive");
  r.critic_offset = j["critic_offset"].number(0.0, 0.999999);
  r.action = mlp_from_json(j["action"], c.n, c.m, trainer::Activation::Tanh);
  r.action_out_offset = j["action_out_offset"].vector(c.m);
  r.action_out_scale = j["action_out_scale"].vector(c.m);
  if (!(r.action_out_scale.minCoeff() > 0.0)) j["action_out_scale"].fail("must be positive");
  r.iterations = j["iterations"].integer_int(0, 100000000);
  r.stop_reason = j["stop_reason"].string();
  const JsonIn hist = j["history"];
  for (std::size_t k = 0, count = hist.size(0, 100000000); k < count; ++k) {
    const JsonIn h = hist[k];
    hdp::Iteration it;
    it.i = h["i"].integer_int(0, 100000000);
    it.value_x0 = h["value_x0"].number();
    it.nondecreasing = h["nondecreasing"].boolean();
    it.bellman_residual = h["bellman_residual"].number();
    it.bellman_relative = h["bellman_relative"].number();
    it.policy_change = h["policy_change"].number();
    it.critic_fit_rms = h["critic_fit_rms"].number();
    it.action_fit_rms = h["action_fit_rms"].number();
    it.critic_scale = h["critic_scale"].number();
    it.fixed_point_max_steps = h["fixed_point_max_steps"].integer_int(0, 1000000000);
    it.seconds = h["seconds"].number();
    r.history.push_back(it);
  }
  if (r.history.empty()) hist.fail("has no iterations");
  return r;
}

IdentifyResult read_identified(const std::string& path, const Config& c, bool force) {
  const json j = read_json_file(path, input_limits().artifact, "identification");
  check_provenance(j, path, c, Stage::Identify, force);
  const JsonIn in(j, path);
  IdentifyResult id = identified_from_json(in, c);
  id.fingerprint = artifact_fingerprint(j);
  if (id.data_log.contains("fingerprint")) {
    const std::string log = fingerprint_field(in["data_log"]["fingerprint"], force);
    if (log.empty()) id.data_log.erase("fingerprint");
  }
  return id;
}

hdp::Result read_trained(const std::string& path, const Config& c, bool force, std::string* identification) {
  const json j = read_json_file(path, input_limits().artifact, "trained networks");
  check_provenance(j, path, c, Stage::Train, force);
  if (identification != nullptr) {
    // (No provenance at all: let through by --force above.)
    const JsonIn in(j, path);
    *identification = "";
    if (in.has("provenance") && in["provenance"].raw().is_object() && in["provenance"].has("identification"))
      *identification = fingerprint_field(in["provenance"]["identification"], force);
  }
  return hdp_from_json(JsonIn(j, path), c);
}

std::string identified_log_fingerprint(const IdentifyResult& id) {
  const json& f = id.data_log.contains("fingerprint") ? id.data_log["fingerprint"] : json();
  return f.is_string() ? f.get<std::string>() : "";
}

std::string identified_log_text(const IdentifyResult& id) {
  const json& path = id.data_log.contains("path") ? id.data_log["path"] : json();
  const std::string name =
      path.is_string() && !path.get<std::string>().empty()
          ? " of '" + printable(std::filesystem::path(path.get<std::string>()).filename().string(), 60) + "'"
          : "";
  return std::to_string(id.log_transitions) + " transitions" + name;
}

std::vector<std::uint8_t> read_blob(const std::string& path, const Config& c, bool force) {
  const std::string text = files::read_file(path, input_limits().blob, "parameter blob", input_limit_hint());
  std::vector<std::uint8_t> bytes(text.begin(), text.end());
  blobio::Decoded d;
  try {
    d = blobio::read(bytes);
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(path + ": " + e.what());
  }
  if (d.dims.n_states != c.n || d.dims.m_inputs != c.m)
    throw std::runtime_error(path + ": parameter blob has " + dims_text(d.dims) +
                             ", the config's plant n=" + std::to_string(c.n) + " m=" + std::to_string(c.m));
  check_blob_provenance(bytes, path, c, force);
  if (!force) check_config_sections(d, path, c);
  return bytes;
}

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
