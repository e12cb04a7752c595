// adp run: every stage end to end into one output folder.
#include "pipeline.hpp"

#include <fmt/core.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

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

void run_all(const Config& c, const std::string& out_dir) {
  check_resources(estimate_run(c));
  RunFolder folder(out_dir, {Input{"--config", c.path}});
  const std::filesystem::path dir = folder.staging();
  json timings = json::object();
  auto t_all = std::chrono::steady_clock::now();

  auto t = std::chrono::steady_clock::now();
  const DataLog log = collect(c, c.collect_samples, c.seed);
  folder.write("log.csv", datalog_csv(log, csv_provenance_line(c, "run", fmt::format("collect: {} transitions, seed {}",
                                                                                    log.size(), c.seed))));
  timings["collect"] = seconds_since(t);

  t = std::chrono::steady_clock::now();
  const IdentifyResult id = identify_stage(c, log);
  json identified = identified_to_json(id);
  identified["provenance"] = provenance(c, "run", Stage::Identify);
  folder.write("identified.json", json_text(identified));
  folder.write("dead_zone.json", json_text(dead_zone_curves(c, id)));
  timings["identify"] = seconds_since(t);

  t = std::chrono::steady_clock::now();
  const hdp::Result trained = train_stage(c, id, log);
  json trained_json = hdp_to_json(trained);
  trained_json["provenance"] = provenance(c, "run", Stage::Train);
  folder.write("trained.json", json_text(trained_json));
  timings["train"] = seconds_since(t);

  t = std::chrono::steady_clock::now();
  const std::vector<std::uint8_t> bytes = export_blob(c, id, trained);
  folder.write("params.bin", std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
  folder.write(header_file_name(c), export_header(c, bytes));
  timings["export"] = seconds_since(t);

  t = std::chrono::steady_clock::now();
  const SilRun run = sil_stage(c, bytes, c.x0, c.steps);
  const json sil = sil_summary(c, run);
  folder.write("trajectory.csv", sil_csv(c, run));
  folder.write("sil.json", json_text(sil));
  timings["sil"] = seconds_since(t);

  t = std::chrono::steady_clock::now();
  const json verify = verify_at(c, bytes, c.x0, c.grid > 1 ? c.grid : 0);
  folder.write("verify.json", json_text(verify));
  timings["verify"] = seconds_since(t);

  json report = run_report(c, id, trained, sil, fixed_point_report(c, bytes, run, 20000), verify);
  timings["total_before_figures"] = seconds_since(t_all);
  report["timings"] = timings;
  folder.write("report.json", json_text(report));

  t = std::chrono::steady_clock::now();
  const std::filesystem::path plot_log = dir / "plot.log";
  const ChildExit status =
      run_program({python_interpreter(), find_script("plot.py").string(), dir.string()}, plot_log);
  if (!status.ok())
    throw std::runtime_error("figures failed (plot.py " + status.text() + "): " + last_line(plot_log));
  std::filesystem::remove(plot_log);
  const double t_fig = seconds_since(t);

  folder.commit(c);
  print_run_summary(c, report, folder.path().string(), t_fig);
}

}  // namespace adp::cli
