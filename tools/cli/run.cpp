// adp run: every stage end to end into one output folder.
#include "pipeline.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <memory>
#include <stdexcept>
#include <string>

#include "artifacts.hpp"
#include "blob_io.hpp"
#include "collect.hpp"
#include "process.hpp"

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
  return last.empty() ? std::string("no message") : last;
}

}  // namespace

void run_all(const Config& c, const std::string& out_dir, const std::string& log_path) {
  namespace fs = std::filesystem;
  if (log_path.empty()) require_simulator(c, "adp run without --log");
  const fs::path final_dir(out_dir);
  const fs::path dir = fs::path(out_dir + ".partial");
  fs::remove_all(dir);
  fs::create_directories(dir);
  json timings = json::object();
  auto t_all = std::chrono::steady_clock::now();

  auto t = std::chrono::steady_clock::now();
  DataLog log;
  if (log_path.empty()) {
    log = collect(c, c.collect.samples, c.seed);
    write_datalog((dir / "log.csv").string(), log, c.collect.layout == "per_tick");
    // What identification sees is what the file holds (a per-tick file
    // drops each run's last transition).
    if (c.collect.layout == "per_tick") log = read_log(c, (dir / "log.csv").string());
    timings["collect"] = seconds_since(t);
  } else {
    log = read_log(c, log_path);
    timings["read_log"] = seconds_since(t);
  }

  t = std::chrono::steady_clock::now();
  const IdentifyResult id = identify_stage(c, log);
  write_json((dir / "identified.json").string(), identified_to_json(id));
  timings["identify"] = seconds_since(t);

  t = std::chrono::steady_clock::now();
  const hdp::Result trained = train_stage(c, id, log);
  write_json((dir / "trained.json").string(), hdp_to_json(trained));
  timings["train"] = seconds_since(t);

  t = std::chrono::steady_clock::now();
  const std::vector<std::uint8_t> bytes = export_blob(c, id, trained);
  blobio::write_file_atomic((dir / "params.bin").string(), bytes);
  write_text_atomic((dir / header_file_name(c)).string(), export_header(c, bytes));
  timings["export"] = seconds_since(t);

  json sil = nullptr, verify = nullptr;
  std::unique_ptr<SilRun> run;
  if (c.has_simulator()) {
    t = std::chrono::steady_clock::now();
    run = std::make_unique<SilRun>(sil_stage(c, bytes, c.x0, c.steps));
    write_sil_csv((dir / "trajectory.csv").string(), *run);
    sil = sil_summary(c, *run);
    write_json((dir / "sil.json").string(), sil);
    timings["sil"] = seconds_since(t);

    t = std::chrono::steady_clock::now();
    verify = verify_at(c, bytes, c.x0, c.grid > 1 ? c.grid : 0, &id.coverage);
    write_json((dir / "verify.json").string(), verify);
    timings["verify"] = seconds_since(t);
  }
  write_json((dir / "coverage.json").string(), coverage_figure_json(c, id, log, verify));

  json report = run_report(c, id, trained, sil, fixed_point_report(c, bytes, run.get(), 20000), verify);
  if (!log_path.empty()) report["log"] = log_path;
  timings["total_before_figures"] = seconds_since(t_all);
  report["timings"] = timings;
  write_json((dir / "report.json").string(), report);

  t = std::chrono::steady_clock::now();
  const fs::path plot_log = dir / "plot.log";
  const int status =
      run_program({python_interpreter(), find_script("plot.py").string(), dir.string()}, plot_log);
  if (status != 0)
    throw std::runtime_error("figures failed (plot.py exit " + std::to_string(status) + "): " +
                             last_line(plot_log));
  fs::remove(plot_log);
  const double t_fig = seconds_since(t);

  fs::remove_all(final_dir);
  fs::rename(dir, final_dir);
  print_run_summary(c, report, final_dir.string(), t_fig);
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
      grid.push_back(json{{"x0", p["x0"]}, {"covered", p["covered"]}, {"gap", p["gap"]},
                          {"worse_than_zero_control", p["worse_than_zero_control"]}, {"bounded", p["bounded"]}});
  return json{{"scenario", c.name},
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
