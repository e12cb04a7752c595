// labels: sil slow
// End to end from a log as a plant is logged: Example 1 in noisy trajectories
// (configs/logs/trajectory-low.toml: episodes from random states under held
// random commands, states read with noise of sigma 1e-3 and the actuator
// output with 1e-2), written the way a user's logger might (columns in its
// own order, a timestamp and a status word, a byte-order mark, CRLF, a
// comment line, a few bad rows), then `adp run --log` with the shipped
// config unchanged. And a config without a simulator, which learns from the
// same log and says that sil and verify need one.
#include <catch2/catch.hpp>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "blob_io.hpp"
#include "collect.hpp"
#include "config.hpp"
#include "pipeline.hpp"
#include "support/files.hpp"

namespace fs = std::filesystem;
using nlohmann::json;
using test_support::env;
using test_support::read_text;
using test_support::write_text;

namespace {

struct TempDir {
  fs::path path;
  explicit TempDir(const std::string& tag)
      : path(fs::temp_directory_path() / ("adp-logs-" + tag + "-" + std::to_string(::getpid()))) {
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
};

json read_json(const fs::path& p) { return json::parse(read_text(p)); }

// The log as a user's logger writes it: its own column order, extra columns,
// a BOM, CRLF, a comment, and every 500th row with a field it could not read.
std::string user_file(const adp::cli::DataLog& log, int* bad_rows) {
  std::string s = "\xEF\xBB\xBF# logger v2, plant example1\r\nt_ms,status,u1,x2_next,x2,episode,v1,x1,x1_next\r\n";
  char buf[256], x2[40];
  *bad_rows = 0;
  for (Eigen::Index k = 0; k < log.size(); ++k) {
    const bool bad = k % 500 == 250;
    *bad_rows += bad;
    std::snprintf(x2, sizeof x2, "%.17g", log.X(1, k));
    std::snprintf(buf, sizeof buf, "%lld,%s,%.17g,%.17g,%s,%lld,%.17g,%.17g,%.17g\r\n", static_cast<long long>(10 * k),
                  bad ? "ERR" : "OK", log.U(0, k), log.Xnext(1, k), bad ? "nan" : x2,
                  static_cast<long long>(log.run_of(k)), log.V(0, k), log.X(0, k), log.Xnext(0, k));
    s += buf;
  }
  return s;
}

}  // namespace

TEST_CASE("logs: adp run --log learns Example 1 from a noisy trajectory log, the shipped config unchanged") {
  const fs::path src = env("ADP_SOURCE_DIR");
  TempDir tmp("e2e");
  const adp::cli::Config c = adp::cli::load_config((src / "configs" / "example1.toml").string(), {},
                                                   (src / "configs" / "logs" / "trajectory-low.toml").string());
  REQUIRE(c.collect.mode == "trajectory");
  const adp::cli::DataLog truth_log = adp::cli::collect(c, c.collect.samples, c.seed);
  int bad_rows = 0;
  const fs::path log_path = tmp.path / "plant_log.csv";
  write_text(log_path, user_file(truth_log, &bad_rows));
  REQUIRE(bad_rows == 8);

  // The shipped config alone: its [collect] table is not what made the log.
  const adp::cli::Config shipped = adp::cli::load_config((src / "configs" / "example1.toml").string());
  const fs::path out = tmp.path / "run";
  adp::cli::run_all(shipped, out.string(), log_path.string());
  const json report = read_json(out / "report.json");
  const json verify = read_json(out / "verify.json");

  // What the reader made of the file.
  const json& info = report.at("identify").at("data_log");
  CHECK(info.at("layout") == "transitions");
  CHECK(info.at("run_columns") == "episode");
  CHECK(info.at("rows").get<int>() == truth_log.size());
  CHECK(info.at("rows_skipped").get<int>() == bad_rows);
  CHECK(info.at("ignored_columns") == json::array({"t_ms", "status"}));
  // Each bad row falls inside an episode and splits it: no transition across it.
  CHECK(info.at("runs").get<int>() == truth_log.info.runs + bad_rows);
  CHECK(report.at("log") == log_path.string());

  // The dead-zone from noisy outputs: breakpoints within 0.01 (target), the
  // 95% intervals around the truth, the output noise estimated.
  const json& dz = report.at("identify").at("dead_zone").at(0);
  CHECK(dz.at("method") == "noisy");
  const double b_l = dz.at("b_l").get<double>(), b_r = dz.at("b_r").get<double>();
  CHECK(std::abs(b_l + 0.1) < 0.01);
  CHECK(std::abs(b_r - 0.1) < 0.01);
  CHECK(dz.at("b_l_interval")[0].get<double>() <= -0.1);
  CHECK(dz.at("b_l_interval")[1].get<double>() >= -0.1);
  CHECK(dz.at("b_r_interval")[0].get<double>() <= 0.1);
  CHECK(dz.at("b_r_interval")[1].get<double>() >= 0.1);
  CHECK(dz.at("output_noise").get<double>() == Approx(0.01).epsilon(0.05));
  CHECK(dz.at("output_noise_estimated").get<bool>());

  // The model: held out by blocks of runs, its error at the noise floor the
  // log itself shows (sensor noise estimated near the true 1e-3).
  const json& model = report.at("identify").at("model");
  CHECK(model.at("holdout_split") == "blocks");
  CHECK(model.at("input") == "identified dead-zone output of the logged command");
  REQUIRE(model.at("noise_floor").is_number());
  const double over_floor = model.at("holdout_over_noise_floor").get<double>();
  CHECK(over_floor >= 0.9);
  CHECK(over_floor <= 1.3);
  for (const json& s : model.at("sensor_noise_estimate")) CHECK(s.get<double>() == Approx(1e-3).epsilon(0.3));

  // Coverage, and the policy: eta >= 0.98 (target), split by coverage.
  const double share = report.at("identify").at("coverage").at("share").get<double>();
  CHECK(share > 0.8);
  const double eta = verify.at("eta").get<double>();
  CHECK(eta >= 0.98);
  const json& grid = verify.at("grid");
  CHECK(grid.at("covered").at("points").get<int>() + grid.at("uncovered").at("points").get<int>() == 49);
  CHECK(grid.at("unbounded").get<int>() == 0);
  for (const json& p : grid.at("points")) CHECK(p.at("covered").is_boolean());
  CHECK(fs::is_regular_file(out / "coverage.json"));
  for (const char* fig : {"coverage.png", "gap_grid.png", "dead_zone_identified.png"})
    CHECK(read_text(out / fig).compare(0, 8, "\x89PNG\r\n\x1a\n") == 0);

  // The identification against the simulator's true dead-zone, as the report
  // gives it: breakpoints within 0.01 and inside their intervals, the inverse
  // table within 5e-3 of the true inverse for |u| >= 0.1 (targets) and, below,
  // within the breakpoint bound (its first node is the breakpoint).
  const json& truth = report.at("identify_vs_truth");
  CHECK(truth.at("breakpoint_error").get<double>() == Approx(std::max(std::abs(b_l + 0.1), std::abs(b_r - 0.1))));
  CHECK(truth.at("breakpoints_in_intervals").get<bool>());
  CHECK(truth.at("inverse_error").get<double>() < 5e-3);
  CHECK(truth.at("inverse_error_near_zero").get<double>() < 0.01);
  CHECK(truth.at("inverse_error_near_zero").get<double>() >= truth.at("breakpoint_error").get<double>() * 0.5);

  // Noisy training widens the monitors: the residual limit comes from the
  // held-out error (8 sigma of it plus the floor), and report.json gives the
  // limits the blob carries.
  const json identified = read_json(out / "identified.json");
  CHECK(identified.at("model").at("holdout_rms_total").get<double>() > 1e-3);
  const std::string blob_text = read_text(out / "params.bin");
  const adp::blobio::Decoded blob = adp::blobio::read(std::vector<std::uint8_t>(blob_text.begin(), blob_text.end()));
  const std::vector<float>& limit = adp::blobio::at(blob.sections, adp::blob::Section::ResidualLimit);
  const json& reported = report.at("monitor").at("residual_limit");
  REQUIRE(reported.size() == limit.size());
  for (std::size_t i = 0; i < limit.size(); ++i) {
    CHECK(reported[i].get<double>() == Approx(limit[i]).epsilon(1e-6));
    CHECK(reported[i].get<double>() >= c.residual_sigmas * 1e-3);  // at least 8 x the sensor noise
  }

  const json& t = report.at("timings");
  std::printf(
      "logs e2e example1 trajectory-low: b_l %.4f [%.4f, %.4f] b_r %.4f [%.4f, %.4f], output noise %.4g, model "
      "held-out / noise floor %.3f, coverage %.1f%%, eta %.5f (covered %s, uncovered %s), stage s: read %.2f "
      "identify %.2f train %.2f export %.2f sil %.2f verify %.2f\n",
      b_l, dz.at("b_l_interval")[0].get<double>(), dz.at("b_l_interval")[1].get<double>(), b_r,
      dz.at("b_r_interval")[0].get<double>(), dz.at("b_r_interval")[1].get<double>(),
      dz.at("output_noise").get<double>(), over_floor, 100 * share, eta, grid.at("covered").at("eta").dump().c_str(),
      grid.at("uncovered").at("eta").dump().c_str(), t.at("read_log").get<double>(), t.at("identify").get<double>(),
      t.at("train").get<double>(), t.at("export").get<double>(), t.at("sil").get<double>(),
      t.at("verify").get<double>());
}

TEST_CASE("logs: a noise-free trajectory log runs end to end though it shows no noise floor") {
  // The model's noise floor is 0 there, so held-out / floor has no value:
  // the summary used to fail on it after every output was written.
  const fs::path src = env("ADP_SOURCE_DIR");
  TempDir tmp("exact");
  write_text(tmp.path / "exact.toml", "[collect]\nmode = \"trajectory\"\nsamples = 4000\nepisode_length = 50\n");
  const adp::cli::Config c =
      adp::cli::load_config((src / "configs" / "example1.toml").string(), {}, (tmp.path / "exact.toml").string());
  const fs::path out = tmp.path / "run";
  CHECK_NOTHROW(adp::cli::run_all(c, out.string()));
  const json report = read_json(out / "report.json");
  CHECK(report.at("identify").at("model").at("holdout_over_noise_floor").is_null());
  CHECK(fs::is_regular_file(out / "params.bin"));
}

TEST_CASE("logs: a config without a simulator learns from a log; sil and verify are left out and said so") {
  const fs::path src = env("ADP_SOURCE_DIR");
  TempDir tmp("nosim");
  std::string text = read_text(src / "configs" / "example1.toml");
  const auto replace = [&](const std::string& from, const std::string& to) {
    const auto at = text.find(from);
    REQUIRE(at != std::string::npos);
    text.replace(at, from.size(), to);
  };
  replace("model = \"example1\"", "states = 2\ninputs = 1");
  replace("dead_zone = [{ preset = \"paper-linear\" }]\n", "");
  replace("iterations = 50\nsamples = 1000", "iterations = 5\nsamples = 300");
  write_text(tmp.path / "my_plant.toml", text);
  const adp::cli::Config c = adp::cli::load_config((tmp.path / "my_plant.toml").string());
  REQUIRE_FALSE(c.has_simulator());
  CHECK_THROWS_WITH(adp::cli::collect(c, 100, 1), Catch::Matchers::Contains("collect needs the config's simulator"));

  const adp::cli::Config sim = adp::cli::load_config((src / "configs" / "example1.toml").string(), {},
                                                     (src / "configs" / "logs" / "trajectory-low.toml").string());
  const adp::cli::DataLog log = adp::cli::collect(sim, 1500, 3);
  test_support::write_text(tmp.path / "log.csv", adp::cli::datalog_csv(log, "", true));
  const fs::path out = tmp.path / "run";
  adp::cli::run_all(c, out.string(), (tmp.path / "log.csv").string());
  const json report = read_json(out / "report.json");
  CHECK(report.at("verify").is_null());
  CHECK_THAT(report.at("verify_skipped").get<std::string>(), Catch::Matchers::Contains("no simulator"));
  CHECK(report.at("identify").at("data_log").at("layout") == "per_tick");
  CHECK(fs::is_regular_file(out / "params.bin"));
  CHECK(fs::is_regular_file(out / "coverage.png"));
  CHECK_FALSE(fs::exists(out / "verify.json"));
  CHECK_FALSE(fs::exists(out / "sil.json"));
  CHECK(report.at("fixed_point").at("status") == "ok");
  CHECK_FALSE(report.at("fixed_point").contains("sil_ticks"));
}
