// labels: per-case
// Early, named errors: a config value a later stage cannot take is refused
// at load with its key and line; x0 is checked against the fault envelope;
// degenerate data is refused with the reason; and the messages are ones a
// user can act on (a byte-order mark shown, no raw binary echoed, the OS
// reason of a failed write, no 310-digit bound for a seed of -1).
#include <catch2/catch.hpp>

#include <algorithm>
#include <filesystem>
#include <functional>
#include <sstream>
#include <string>
#include <vector>

#include "config.hpp"
#include "support/adp_process.hpp"
#include "support/refusal.hpp"

namespace fs = std::filesystem;
using Catch::Matchers::Contains;
using Catch::Matchers::StartsWith;
using namespace test_support;

namespace {

// adp run on the small config with one edit: refused at load.
std::string run_refused(const std::string& from, const std::string& to) {
  Sandbox s("run");
  write_text(s / "c.toml", edit(small_config_text(), from, to));
  return refused(s, {"run", "--config", "c.toml", "--out", "res"});
}

// The 1-based line of the config that holds `text`.
std::string line_of(const std::string& config, const std::string& text) {
  const auto at = config.find(text);
  REQUIRE(at != std::string::npos);
  return std::to_string(1 + std::count(config.begin(), config.begin() + static_cast<std::ptrdiff_t>(at), '\n'));
}

// The chain's log with every data row changed by f(fields).
std::string log_with(const std::function<void(std::vector<std::string>&)>& f) {
  std::string out;
  std::istringstream in(read_text(chain() / "log.csv"));
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#' || line[0] == 'x') {
      out += line + "\n";
      continue;
    }
    std::vector<std::string> fields;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) fields.push_back(cell);
    f(fields);
    for (std::size_t i = 0; i < fields.size(); ++i) out += (i ? "," : "") + fields[i];
    out += "\n";
  }
  return out;
}

std::string identify_refused(const std::string& log) {
  Sandbox s("identify");
  write_text(s / "log.csv", log);
  return refused(s,
                 {"identify", "--config", (chain() / "small.toml").string(), "--log", "log.csv", "--out", "id.json"});
}

}  // namespace

TEST_CASE("a gamma of 1 is refused where verify runs naming cost.gamma and its line", "[sil]") {
  const std::string text = edit(small_config_text(), "\ngamma = 0.35", "\ngamma = 1.0");
  Sandbox s("gamma");
  write_text(s / "c.toml", text);
  const std::string err = refused(s, {"run", "--config", "c.toml", "--out", "res"});
  CHECK_THAT(err, Contains("c.toml:" + line_of(text, "gamma = 1.0") + ": 'cost.gamma' = 1: verify needs gamma < 1"));
  // Training alone takes it.
  CHECK_NOTHROW(adp::cli::load_config((s / "c.toml").string()));
}

TEST_CASE("a value outside its range is shown as written", "[sil]") {
  CHECK_THAT(run_refused("\ngamma = 0.35", "\ngamma = 1.0000001"),
             Contains("'cost.gamma' must be in (0, 1] (it is 1.0000001)"));
  CHECK_THAT(run_refused("[networks]\n", "[identify]\nholdout = 0.95\n\n[networks]\n"),
             Contains("'identify.holdout' must be in (0, 0.9) (it is 0.95)"));
  CHECK_THAT(run_refused("[networks]\n", "[identify]\noutput_noise = -1\n\n[networks]\n"), Contains("(it is -1)"));
}

TEST_CASE("per-tick rows of independent states are refused before anything is collected", "[sil]") {
  CHECK_THAT(run_refused("[collect]\n", "[collect]\nlayout = \"per_tick\"\n"),
             Contains("'collect.layout' = \"per_tick\" needs runs of consecutive ticks") &&
                 Contains("set mode = \"trajectory\" or \"closed_loop\""));
}

TEST_CASE("a coverage grid of one cell is refused naming the key", "[sil]") {
  CHECK_THAT(run_refused("[networks]\n", "[identify]\ncoverage_cells = 1\n\n[networks]\n"),
             Contains("'identify.coverage_cells' = 1 makes the whole envelope one cell") &&
                 Contains("give 0 (chosen from the log's size) or at least 2"));
}

TEST_CASE("a held-out share of a handful of transitions is refused", "[sil][needs:chain]") {
  Sandbox s("holdout");
  for (const char* share : {"1e-9", "0.01"}) {
    write_text(s / "c.toml", edit(small_config_text(), "[networks]\n",
                                  std::string("[identify]\nholdout = ") + share + "\n\n[networks]\n"));
    CHECK_THAT(refused(s,
                       {"identify", "--config", "c.toml", "--log", (chain() / "log.csv").string(), "--out", "id.json"}),
               Contains("of the 1500 transitions identification uses") && Contains("needs at least 20") &&
                   Contains("set identify.holdout to at least 0.0133"));
  }
}

TEST_CASE("a gamma whose verify horizon is too long is refused", "[sil]") {
  CHECK_THAT(run_refused("\ngamma = 0.35", "\ngamma = 0.99999"), Contains("more than 100000 steps"));
}

TEST_CASE("a table size no compiled controller has is refused naming the key", "[sil]") {
  const std::string err = run_refused("[networks]\n", "[networks]\nlut_points = 4096\n");
  CHECK_THAT(err, Contains("no controller is compiled") && Contains("table 4096"));
}

TEST_CASE("too few collected samples for training are refused naming the need", "[sil]") {
  CHECK_THAT(run_refused("samples = 1500", "samples = 200"),
             Contains("'collect.samples' = 200 is too few for adp run") && Contains("at least 360"));
  CHECK_THAT(run_refused("samples = 1500", "samples = 50"), Contains("'collect.samples' = 50 is outside [100,"));
}

TEST_CASE("adaptation settings a float cannot hold are refused naming the key", "[sil]") {
  CHECK_THAT(run_refused("[monitor]\n", "[adapt]\ncovariance = 1e-38\n\n[monitor]\n"),
             Contains("'adapt.covariance' must be in [1e-6, 1e6]"));
  CHECK_THAT(run_refused("[monitor]\n", "[adapt]\ngain_range = [1e-38, 16]\n\n[monitor]\n"),
             Contains("'adapt.gain_range' must be [min, max] with 0.01 <= min"));
}

TEST_CASE("a command limit of 1e308 is refused", "[sil]") {
  CHECK_THAT(run_refused("command_min = [-2.1]", "command_min = [-1e308]"),
             Contains("within +-1e6 on channel 0 (v1, u1)"));
}

TEST_CASE("command limits inside the dead band name the channel by its log columns", "[sil]") {
  CHECK_THAT(run_refused("command_min = [-2.1]", "command_min = [-0.05]"),
             Contains("command limits must lie outside the dead band of channel 0 (v1, u1)"));
}

TEST_CASE("a cost that overflows float32 is refused", "[sil]") {
  CHECK_THAT(run_refused("Q = [[1.0, 0.0], [0.0, 1.0]]", "Q = [[1e308, 0.0], [0.0, 1e308]]"),
             Contains("'cost.Q' entries must lie within +-1e30"));
  CHECK_THAT(run_refused("Q = [[1.0, 0.0], [0.0, 1.0]]", "Q = [[1e29, 0.0], [0.0, 1e29]]"),
             Contains("the stage cost x'Qx + W(u) reaches"));
}

TEST_CASE("an infinite residual floor is refused", "[sil]") {
  CHECK_THAT(run_refused("[monitor]\n", "[monitor]\nresidual_floor = inf\n"),
             Contains("'monitor.residual_floor' must be a finite number"));
}

TEST_CASE("command_min above command_max says so", "[sil]") {
  std::string t = edit(small_config_text(), "command_min = [-2.1]", "command_min = [2.5]");
  Sandbox s("order");
  write_text(s / "c.toml", t);
  CHECK_THAT(refused(s, {"collect", "--config", "c.toml", "--out", "l.csv"}),
             Contains("command_min must be below command_max on channel 0 (v1, u1)"));
}

TEST_CASE("run.x0 outside the fault envelope is refused", "[sil]") {
  CHECK_THAT(run_refused("x0 = [1.0, -1.0]", "x0 = [5.0, -1.0]"), Contains("'run.x0' lies outside the fault envelope"));
}

TEST_CASE("sil and verify refuse an x0 outside the fault envelope", "[sil][needs:chain]") {
  Sandbox s("x0");
  const std::string cfg = (chain() / "small.toml").string(), blob = (chain() / "params.bin").string();
  CHECK_THAT(refused(s, {"sil", "--config", cfg, "--params", blob, "--x0", "1e6,-1e6", "--json", "s.json"}),
             Contains("--x0: x1 = 1e+06 lies outside the fault envelope [-4, 4]"));
  CHECK_THAT(refused(s, {"verify", "--config", cfg, "--params", blob, "--x0", "0,4.5"}),
             Contains("--x0: x2 = 4.5 lies outside the fault envelope"));
  // Just past the bound: printed as written, not rounded onto the bound.
  CHECK_THAT(refused(s, {"sil", "--config", cfg, "--params", blob, "--x0", "4.0000001,0", "--json", "s.json"}),
             Contains("--x0: x1 = 4.0000001 lies outside the fault envelope [-4, 4]"));
}

TEST_CASE("a constant state in the log is refused with the reason", "[sil][needs:chain]") {
  CHECK_THAT(identify_refused(log_with([](std::vector<std::string>& f) { f[1] = "0.5"; })),
             Contains("log.csv: x2 is 0.5 in every row"));
}

TEST_CASE("a state that never changes is refused with the reason", "[sil][needs:chain]") {
  CHECK_THAT(identify_refused(log_with([](std::vector<std::string>& f) { f[5] = f[1]; })),
             Contains("x2_next equals x2 in every row"));
}

TEST_CASE("a log with no samples on one side of the band is refused with the reason", "[sil][needs:chain]") {
  CHECK_THAT(identify_refused(log_with([](std::vector<std::string>& f) {
               if (std::stod(f[3]) < 0.0) f[3] = "0";
             })),
             Contains("only 0 samples with u < 0"));
}

TEST_CASE("a seed of -1 is one short line", "[sil]") {
  Sandbox s("seed");
  write_text(s / "c.toml", small_config_text());
  const std::string err = refused(s, {"collect", "--config", "c.toml", "--out", "l.csv", "--seed", "-1"});
  CHECK_THAT(err, Contains("--seed"));
  CHECK(err.size() < 160);
}

TEST_CASE("a control byte in a log header is shown", "[sil][needs:chain]") {
  // (A UTF-8 byte-order mark is part of the data-log contract and read:
  // test_datalog.)
  const std::string log = read_text(chain() / "log.csv");  // its first line is the provenance
  const std::string err = identify_refused("\x01" + log.substr(log.find('\n') + 1));
  CHECK_THAT(err, Contains("'\\x01x1,x2,v1"));
}

TEST_CASE("a binary file as a config is one readable line", "[sil]") {
  Sandbox s("binary");
  std::string junk =
      "\x7f"
      "ELF\x02\x01\x01";
  for (int i = 0; i < 200; ++i) junk += static_cast<char>((i * 37) & 0xFF);
  write_text(s / "c.toml", junk);
  const std::string err = refused(s, {"collect", "--config", "c.toml", "--out", "l.csv"});
  for (std::size_t i = 0; i + 1 < err.size(); ++i) {
    const auto c = static_cast<unsigned char>(err[i]);
    INFO("byte " << i << " is " << static_cast<int>(c));
    CHECK((c >= 0x20 && c != 0x7F));
  }
}

TEST_CASE("a write that fails gives the OS reason", "[sil]") {
  Sandbox s("oserror");
  write_text(s / "c.toml", small_config_text());
  // /proc takes no new files, whoever asks: the reason is the system's own.
  const std::string err = refused(s, {"collect", "--config", "c.toml", "--out", "/proc/adp-log.csv"});
  CHECK_THAT(err, Contains("/proc"));
  CHECK((err.find("No such file or directory") != std::string::npos ||
         err.find("Permission denied") != std::string::npos || err.find("Read-only") != std::string::npos));
}

TEST_CASE("train refuses a log whose state never changes instead of a perfect residual", "[sil][needs:chain]") {
  Sandbox s("train");
  write_text(s / "log.csv", log_with([](std::vector<std::string>& f) { f[4] = f[0]; }));
  CHECK_THAT(refused(s, {"train", "--config", (chain() / "small.toml").string(), "--log", "log.csv", "--identified",
                         (chain() / "identified.json").string(), "--out", "t.json"}),
             Contains("x1_next equals x1 in every row"));
}
