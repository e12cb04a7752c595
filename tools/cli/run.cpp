// adp run: every stage end to end into one output folder.
#include "pipeline.hpp"

#include <fmt/core.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <memory>
#include <stdexcept>
#include <string>

#include "adp/files/files.hpp"
#include "artifacts.hpp"
#include "collect.hpp"
#include "outputs.hpp"
#include "process.hpp"
#include "provenance.hpp"
#include "resources.hpp"
#include "text.hpp"

namespace adp::cli {

using Eigen::MatrixXd;
using Eigen::VectorXd;

namespace {

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// The last non-empty line of a text file (a child's error), or a note that
// there is none.
std::string last_line(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::string line, last;
  while (std::getline(in, line))
    if (!line.empty()) last = line;
  return last.empty() ? std::string("no message") : printable(last, 300);
}

}  // namespace

void run_all(const Config& c, const std::string& out_dir, const std::string& log_path,
             const std::string& collect_file) {
  if (log_path.empty()) require_simulator(c, "adp run without --log");
  std::vector<Input> inputs{{"--config", c.path}};
  if (!collect_file.empty()) inputs.push_back({"--collect", collect_file});
  if (!c.collect.params.empty()) inputs.push_back({"collect.params", c.collect.params});
  std::uint64_t log_bytes = 0;
  if (!log_path.empty()) {
    inputs.push_back({"--log", log_path});
    log_bytes = files::check_input_file(log_path, input_limits().log, "data log", input_limit_hint());
  }
  check_resources(estimate_run(c, log_path.empty() ? -1 : static_cast<long long>(log_bytes)));
  RunFolder folder(out_dir, inputs);
  const std::filesystem::path dir = folder.staging();
  json timings = json::object();
  auto t_all = std::chrono::steady_clock::now();

  auto t = std::chrono::steady_clock::now();
  DataLog log;
  if (log_path.empty()) {
    log = collect(c, c.collect.samples, c.seed);
    const std::string text = datalog_csv(log,
                                         csv_provenance_line(c, "run",
                                                             fmt::format("collect: {} {} transitions, seed {}",
                                                                         c.collect.mode, log.size(), c.seed)),
                                         c.collect.layout == "per_tick");
    folder.write("log.csv", text);
    // What identification sees is what the file holds (a per-tick file
    // drops each run's last transition).
    if (c.collect.layout == "per_tick") log = read_log(c, (dir / "log.csv").string());
    log.info.path = "log.csv";  // the run folder's (not where it is staged)
    timings["collect"] = seconds_since(t);
  } else {
    log = read_log(c, log_path);
    timings["read_log"] = seconds_since(t);
  }

  t = std::chrono::steady_clock::now();
  const IdentifyResult id = identify_stage(c, log);
  json identified = identified_to_json(id);
  identified["provenance"] = provenance(c, "run", Stage::Identify);
  folder.write("identified.json", json_text(identified));
  if (c.has_simulator()) folder.write("dead_zone.json", json_text(dead_zone_curves(c, id)));
  timings["identify"] = seconds_since(t);

  t = std::chrono::steady_clock::now();
  const hdp::Result trained = train_stage(c, id, log);
  json trained_json = hdp_to_json(trained);
  trained_json["provenance"] = provenance(c, "run", Stage::Train);
  trained_json["provenance"]["identification"] = artifact_fingerprint(identified);
  folder.write("trained.json", json_text(trained_json));
  timings["train"] = seconds_since(t);

  t = std::chrono::steady_clock::now();
  const std::vector<std::uint8_t> bytes = export_blob(c, id, trained);
  folder.write("params.bin", std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
  folder.write(header_file_name(c), export_header(c, bytes));
  timings["export"] = seconds_since(t);

  json sil = nullptr, verify = nullptr;
  std::unique_ptr<SilRun> run;
  if (c.has_simulator()) {
    t = std::chrono::steady_clock::now();
    run = std::make_unique<SilRun>(sil_stage(c, bytes, c.x0, c.steps));
    sil = sil_summary(c, *run);
    folder.write("trajectory.csv", sil_csv(c, *run));
    folder.write("sil.json", json_text(sil));
    timings["sil"] = seconds_since(t);

    t = std::chrono::steady_clock::now();
    verify = verify_at(c, bytes, c.x0, c.grid > 1 ? c.grid : 0, &id.coverage);
    folder.write("verify.json", json_text(verify));
    timings["verify"] = seconds_since(t);
  }
  folder.write("coverage.json", json_text(coverage_figure_json(c, id, log, verify)));

  json report = run_report(c, id, trained, sil, fixed_point_report(c, bytes, run.get(), 20000), verify);
  if (!log_path.empty()) report["log"] = log_path;
  timings["total_before_figures"] = seconds_since(t_all);
  report["timings"] = timings;
  folder.write("report.json", json_text(report));

  t = std::chrono::steady_clock::now();
  const std::filesystem::path plot_log = dir / "plot.log";
  const ChildExit status = run_program({python_interpreter(), find_script("plot.py").string(), dir.string()}, plot_log);
  if (!status.ok()) throw std::runtime_error("figures failed (plot.py " + status.text() + "): " + last_line(plot_log));
  std::filesystem::remove(plot_log);
  const double t_fig = seconds_since(t);

  folder.commit(c);
  print_run_summary(c, report, folder.path().string(), t_fig);
}

json coverage_figure_json(const Config& c, const IdentifyResult& id, const DataLog& log, const json& verify) {
  // At most kFigureSamples states of the log, evenly spread through it.
  constexpr Eigen::Index kFigureSamples = 4000;
  const Eigen::Index N = log.size(), step = std::max<Eigen::Index>(1, (N + kFigureSamples - 1) / kFigureSamples);
  json states = json::array();
  for (Eigen::Index k = 0; k < N; k += step)
    states.push_back(std::vector<double>(log.X.col(k).data(), log.X.col(k).data() + c.n));
  json grid = json::array();
  if (!verify.is_null() && verify.contains("grid"))
    for (const json& p : verify["grid"]["points"])
      grid.push_back(json{{"x0", p["x0"]},
                          {"covered", p["covered"]},
                          {"gap", p["gap"]},
                          {"worse_than_zero_control", p["worse_than_zero_control"]},
                          {"bounded", p["bounded"]}});
  return json{{"provenance", provenance(c, "run", Stage::Identify)},
              {"scenario", c.name},
              {"coverage", coverage_to_json(id.coverage)},
              {"train_min", std::vector<double>(c.train_min.data(), c.train_min.data() + c.n)},
              {"train_max", std::vector<double>(c.train_max.data(), c.train_max.data() + c.n)},
              {"fault_min", std::vector<double>(c.fault_min.data(), c.fault_min.data() + c.n)},
              {"fault_max", std::vector<double>(c.fault_max.data(), c.fault_max.data() + c.n)},
              {"states", states},
              {"states_every", step},
              {"verify_grid", grid}};
}

}  // namespace adp::cli
