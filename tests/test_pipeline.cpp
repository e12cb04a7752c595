// labels: sil slow
// `adp run` end to end on the paper's Example 1 (configs/example1.toml),
// through adp::cli::run_all, and what its result folder must show: the
// identified breakpoints, the model's held-out error, eta on the 7x7 grid,
// the optimality gap at x0, every figure, a blob the firmware reader loads,
// a generated header that compiles and carries the same bytes, and a rerun
// that is bit-identical.
#include <catch2/catch.hpp>

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>
#include <nlohmann/json.hpp>
#include <regex>
#include <stdexcept>
#include <string>
#include <vector>

#include "adp/blob_reader.hpp"
#include "adp/params.hpp"
#include "config.hpp"
#include "pipeline.hpp"
#include "support/files.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

using test_support::env;
using test_support::quote;
using test_support::read_text;

json read_json(const fs::path& p) { return json::parse(read_text(p)); }

// The figure names plot.py promises (its FIGURES tuple): the one list.
std::vector<std::string> promised_figures(const fs::path& plot_py) {
  const std::string text = read_text(plot_py);
  const auto begin = text.find("FIGURES = (");
  REQUIRE(begin != std::string::npos);
  const auto end = text.find(')', begin);
  REQUIRE(end != std::string::npos);
  const std::string body = text.substr(begin, end - begin);
  std::vector<std::string> names;
  const std::regex name("\"([A-Za-z0-9_]+\\.png)\"");
  for (auto it = std::sregex_iterator(body.begin(), body.end(), name); it != std::sregex_iterator(); ++it)
    names.push_back((*it)[1].str());
  return names;
}

// The C++ compiler this build uses, from the CMake cache.
std::string cxx_compiler(const fs::path& build_dir) {
  std::ifstream in(build_dir / "CMakeCache.txt");
  std::string line;
  const std::string key = "CMAKE_CXX_COMPILER:";
  while (std::getline(in, line))
    if (line.rfind(key, 0) == 0) return line.substr(line.find('=') + 1);
  return "c++";
}

// The bytes of the header's kParams initialiser.
std::vector<std::uint8_t> header_bytes(const std::string& text) {
  const auto begin = text.find("kParams[");
  REQUIRE(begin != std::string::npos);
  const auto open = text.find('{', begin), close = text.find("};", begin);
  REQUIRE(open != std::string::npos);
  REQUIRE(close != std::string::npos);
  const std::string body = text.substr(open + 1, close - open - 1);
  std::vector<std::uint8_t> out;
  const std::regex byte("0x([0-9a-fA-F]{2})");
  for (auto it = std::sregex_iterator(body.begin(), body.end(), byte); it != std::sregex_iterator(); ++it)
    out.push_back(static_cast<std::uint8_t>(std::stoul((*it)[1].str(), nullptr, 16)));
  return out;
}

struct TempDir {
  fs::path path;
  TempDir() : path(fs::temp_directory_path() / ("adp-pipeline-" + std::to_string(::getpid()))) {
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
};

}  // namespace

TEST_CASE("pipeline: adp run on example1 meets the paper's numbers and reruns bit-identically") {
  const fs::path src = env("ADP_SOURCE_DIR"), build = env("ADP_BUILD_DIR");
  TempDir tmp;
  const adp::cli::Config c = adp::cli::load_config((src / "configs" / "example1.toml").string());
  REQUIRE(c.grid == 7);
  const fs::path out = tmp.path / "example1";
  adp::cli::run_all(c, out.string());
  REQUIRE(fs::is_directory(out));
  for (const auto& e : fs::directory_iterator(tmp.path))  // no staging folder, lock or old version left
    CHECK(e.path().filename().string().find(".adp-") == std::string::npos);
  CHECK(fs::is_regular_file(out / "adp-manifest.json"));

  const json report = read_json(out / "report.json");
  const json verify = read_json(out / "verify.json");

  // Identification: the breakpoints +-0.1 and the model's held-out error.
  const json& dz = report.at("identify").at("dead_zone");
  REQUIRE(dz.size() == 1);
  const double b_l = dz[0].at("b_l").get<double>(), b_r = dz[0].at("b_r").get<double>();
  const json& model = report.at("identify").at("model");
  const double holdout_relative = model.at("holdout_rms").get<double>() / model.at("increment_rms").get<double>();
  CHECK(b_l == Approx(-0.1).margin(0.01));
  CHECK(b_r == Approx(0.1).margin(0.01));
  CHECK(holdout_relative <= 0.01);

  // The fixed-point backend represents the exported networks: the action
  // within 1e-3 (tanh units), the model within 5% of the residual limit;
  // its SIL from x0 follows the float one (test_fixed_sil's budgets: cost
  // within 1e-5 relative, commands on the same side of the band within
  // 2e-3; measured 3e-8, 4.9e-4 and no tick across the band).
  const json& fixed = report.at("fixed_point");
  REQUIRE(fixed.at("status") == "ok");
  CHECK(fixed.at("action_max_error").get<double>() <= 1e-3);
  CHECK(fixed.at("model_max_error_share_of_residual_limit").get<double>() <= 0.05);
  CHECK(std::fabs(fixed.at("sil_cost_relative_difference").get<double>()) <= 1e-5);
  CHECK(fixed.at("sil_max_command_difference_same_side").get<double>() <= 2e-3);
  CHECK(fixed.at("sil_ticks").get<int>() == c.steps);
  CHECK(fixed.at("sil_ticks_across_band").get<int>() <= c.steps / 100);

  // Value iteration: V^i(x0) nondecreasing (Theorem 1) up to the critic's fit
  // noise once converged (0.1% of the final value per iteration).
  const json& hist = report.at("train").at("history");
  REQUIRE(hist.size() == report.at("train").at("iterations").get<std::size_t>());
  REQUIRE(hist.size() >= static_cast<std::size_t>(c.iterations));
  const double v_last = hist.back().at("value_x0").get<double>();
  int strict_decreases = 0;
  double worst_drop = 0.0;
  for (std::size_t i = 1; i < hist.size(); ++i) {
    const double drop = hist[i - 1].at("value_x0").get<double>() - hist[i].at("value_x0").get<double>();
    if (drop > 0) ++strict_decreases;
    worst_drop = std::max(worst_drop, drop);
    CHECK(drop <= 1e-3 * v_last);
  }

  // Verification: eta on the 7x7 grid and the gap at x0.
  REQUIRE(verify.at("grid").at("grid_points").get<int>() == 49);
  REQUIRE(verify.at("eta").is_number());
  const double eta = verify.at("eta").get<double>();
  const json& p0 = verify.at("points").at(0);
  REQUIRE(p0.at("x0") == json::array({1.0, -1.0}));
  const double gap = p0.at("gap").get<double>();
  CHECK(eta >= 0.98);
  CHECK(gap >= -1e-9);  // V* is the optimum: no policy beats it
  CHECK(gap <= 1e-3);

  // The critic at x0 against V* (issue target 1%; measured -0.29%).
  const double critic_error = report.at("verify").at("critic_error").get<double>();
  CHECK(std::abs(critic_error) <= 0.01);
  std::printf(
      "pipeline example1: b_l %.5f b_r %.5f, model held-out %.4f%% of the RMS increment, eta %.5f, gap at x0 "
      "%.5f%%, critic error at x0 %+.3f%%, V^i(x0) strict decreases %d (worst %.3g = %.4f%% of V)\n",
      b_l, b_r, 100.0 * holdout_relative, eta, 100.0 * gap, 100.0 * critic_error, strict_decreases, worst_drop,
      100.0 * worst_drop / v_last);

  // The figures' dead-zone data: the true curve and the identified table's
  // nodes, from adp (plot.py computes neither).
  const json curves = read_json(out / "dead_zone.json");
  REQUIRE(curves.at("channels").size() == 1);
  const json& ch = curves["channels"][0];
  CHECK(ch.at("true").at("b_r").get<double>() == 0.1);
  CHECK(ch.at("identified").at("b_r").get<double>() == b_r);
  for (const char* side : {"positive", "negative"}) {
    const json& nodes = ch.at("identified").at("table").at(side);
    REQUIRE(nodes.at("v").size() == static_cast<std::size_t>(c.lut_points));
    REQUIRE(nodes.at("u").size() == nodes.at("v").size());
    double worst = 0.0;
    for (std::size_t i = 0; i < nodes["u"].size(); ++i)
      worst = std::max(worst, std::fabs(nodes["u"][i].get<double>() - nodes.at("true_u")[i].get<double>()));
    CHECK(worst <= 1e-3);  // the inverse table's target
  }

  // Every promised figure, a PNG.
  const auto figures = promised_figures(src / "tools" / "python" / "plot.py");
  CHECK(figures.size() >= 7);
  for (const auto& f : figures) {
    INFO("figure " << f);
    REQUIRE(fs::is_regular_file(out / f));
    const std::string png = read_text(out / f);
    CHECK(png.size() > 1000);
    CHECK(png.compare(0, 8, "\x89PNG\r\n\x1a\n") == 0);
  }

  // The blob loads with the firmware reader into the paper's shape.
  const std::string bin = read_text(out / "params.bin");
  const std::vector<std::uint8_t> bytes(bin.begin(), bin.end());
  auto params = std::make_unique<adp::Params<adp::PaperShape>>();
  CHECK(adp::blob::load(bytes.data(), bytes.size(), *params) == adp::blob::Status::Ok);
  CHECK(params->gamma == Approx(0.35f));

  // The generated header carries the same bytes and compiles on its own,
  // with its shape, size and CRC checked at compile time.
  const fs::path header = out / "params_example1.hpp";
  REQUIRE(fs::is_regular_file(header));
  CHECK(header_bytes(read_text(header)) == bytes);
  {
    const fs::path tu = tmp.path / "header_check.cpp";
    std::ofstream(tu) << "#include <type_traits>\n#include \"" << header.string() << "\"\n"
                      << "namespace b = adp::baked::example1;\n"
                      << "static_assert(std::is_same_v<b::ParamsShape, adp::PaperShape>);\n"
                      << "static_assert(sizeof b::kParams == " << bytes.size() << ");\n"
                      << "static_assert(b::kParamsCrc == ((std::uint32_t)b::kParams[sizeof b::kParams - 4] | "
                         "((std::uint32_t)b::kParams[sizeof b::kParams - 3] << 8) | "
                         "((std::uint32_t)b::kParams[sizeof b::kParams - 2] << 16) | "
                         "((std::uint32_t)b::kParams[sizeof b::kParams - 1] << 24)));\n";
    const std::string cmd = quote(cxx_compiler(build)) + " -std=c++17 -fsyntax-only -Wall -Wextra -Werror -I" +
                            quote((src / "firmware" / "include").string()) + " -I" +
                            quote((src / "hal" / "include").string()) + " " + quote(tu.string()) + " > " +
                            quote((tmp.path / "cc.log").string()) + " 2>&1";
    const int rc = std::system(cmd.c_str());
    INFO("compiler output: " << read_text(tmp.path / "cc.log"));
    CHECK(rc == 0);
  }

  // A rerun is bit-identical.
  const fs::path again = tmp.path / "again";
  adp::cli::run_all(c, again.string());
  CHECK(read_text(again / "params.bin") == bin);
  CHECK(read_text(again / "verify.json") == read_text(out / "verify.json"));
  CHECK(read_text(again / "log.csv") == read_text(out / "log.csv"));
  CHECK(read_text(again / "trajectory.csv") == read_text(out / "trajectory.csv"));
  CHECK(read_text(again / "dead_zone.json") == read_text(out / "dead_zone.json"));
  CHECK(read_text(again / header.filename()) == read_text(header));
  for (const auto& f : figures) {
    INFO("figure " << f);
    CHECK(read_text(again / f) == read_text(out / f));
  }
}
