// labels: unit
// The adp command line, run as a program: every bad input ends with a
// non-zero exit, exactly one line on stderr that starts with "adp: error:"
// and names the problem (and the line, where the input has lines), and no
// output file, whole or partial, left behind. Then the good path, one verb
// at a time, its outputs, --help of every verb, and bit-identical reruns.
#include <catch2/catch.hpp>

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "support/files.hpp"

namespace fs = std::filesystem;
using Catch::Matchers::Contains;
using Catch::Matchers::StartsWith;
using nlohmann::json;

namespace {

using test_support::env;
using test_support::quote;
using test_support::read_text;
using test_support::write_text;

fs::path source_dir() { return env("ADP_SOURCE_DIR"); }
fs::path adp_binary() { return fs::path(env("ADP_BUILD_DIR")) / "tools" / "adp"; }

// A fresh folder under the system temp directory, removed afterwards. The
// program's captured stdout and stderr go to a sibling folder, so `dir`
// holds only what the test and the program put there.
class TempDir {
 public:
  explicit TempDir(const std::string& tag) {
    static std::atomic<int> counter{0};
    const std::string stem = "adp-cli-" + std::to_string(::getpid()) + "-" + std::to_string(counter++) + "-" + tag;
    root_ = fs::temp_directory_path() / stem;
    fs::remove_all(root_);
    fs::create_directories(root_ / "work");
    fs::create_directories(root_ / "capture");
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(root_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;

  fs::path dir() const { return root_ / "work"; }
  fs::path operator/(const std::string& name) const { return dir() / name; }
  fs::path capture() const { return root_ / "capture"; }

  std::set<std::string> files() const {
    std::set<std::string> out;
    for (const auto& e : fs::directory_iterator(dir())) out.insert(e.path().filename().string());
    return out;
  }

 private:
  fs::path root_;
};

struct Run {
  int code = -1;
  std::string out, err;
};

// Runs `adp <args>` in t.dir(); arguments are passed through the shell as
// given, so paths in them must be quoted by the caller (see q()).
Run adp(const TempDir& t, const std::string& args) {
  const fs::path out = t.capture() / "stdout", err = t.capture() / "stderr";
  const std::string cmd = "cd " + quote(t.dir().string()) + " && " + quote(adp_binary().string()) + " " + args + " > " +
                          quote(out.string()) + " 2> " + quote(err.string());
  const int status = std::system(cmd.c_str());
  Run r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
  r.out = read_text(out);
  r.err = read_text(err);
  return r;
}

std::string q(const fs::path& p) { return quote(p.string()); }

std::size_t count_lines(const std::string& s) {
  std::size_t n = 0;
  for (char c : s) n += c == '\n' ? 1 : 0;
  return n;
}

// The contract for every refused input.
void check_refused(const Run& r, const std::vector<std::string>& mentions) {
  INFO("stderr: " << r.err);
  CHECK(r.code != 0);
  CHECK(count_lines(r.err) == 1);
  CHECK(!r.err.empty());
  CHECK(r.err.back() == '\n');
  CHECK_THAT(r.err, StartsWith("adp: error:"));
  for (const auto& m : mentions) CHECK_THAT(r.err, Contains(m));
}

// Runs the command and checks it is refused and leaves the folder as it was.
void expect_refused(const TempDir& t, const std::string& args, const std::vector<std::string>& mentions) {
  INFO("adp " << args);
  const auto before = t.files();
  const Run r = adp(t, args);
  check_refused(r, mentions);
  const auto after = t.files();
  for (const auto& f : after) {
    INFO("left behind: " << f);
    CHECK(before.count(f) == 1);
  }
}

// text with the single occurrence of `from` replaced; a changed shipped
// config that no longer contains `from` fails the test rather than testing
// nothing.
std::string edit(const std::string& text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  REQUIRE(at != std::string::npos);
  REQUIRE(text.find(from, at + 1) == std::string::npos);
  return text.substr(0, at) + to + text.substr(at + from.size());
}

// 1-based number of the one line that starts with `start`.
int line_starting(const std::string& text, const std::string& start) {
  const std::string needle = "\n" + start;
  const auto at = text.find(needle);
  REQUIRE(at != std::string::npos);
  REQUIRE(text.find(needle, at + 1) == std::string::npos);
  return 2 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(at), '\n'));
}

std::string example1_text() { return read_text(source_dir() / "configs" / "example1.toml"); }

// example1.toml with small sizes, so the good path takes seconds.
std::string small_config_text() {
  std::string s = example1_text();
  s = edit(s, "[collect]\nsamples = 4000", "[collect]\nsamples = 1500");
  s = edit(s, "iterations = 50\nsamples = 1000", "iterations = 5\nsamples = 300");
  s = edit(s, "grid = 7", "grid = 2");
  return s;
}

std::vector<std::string> csv_lines(const std::string& text) {
  std::vector<std::string> lines;
  std::stringstream ss(text);
  std::string line;
  while (std::getline(ss, line)) lines.push_back(line);
  return lines;
}

// The lines of a CSV adp wrote, without its '#' provenance line: the header
// is line 0.
std::vector<std::string> data_lines(const std::string& text) {
  std::vector<std::string> lines;
  for (const std::string& l : csv_lines(text))
    if (l.empty() || l[0] != '#') lines.push_back(l);
  return lines;
}

std::string join_lines(const std::vector<std::string>& lines) {
  std::string s;
  for (const auto& l : lines) s += l + "\n";
  return s;
}

std::vector<std::string> split(const std::string& line, char sep) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  std::string f;
  while (std::getline(ss, f, sep)) out.push_back(f);
  return out;
}

std::string join(const std::vector<std::string>& fields, char sep) {
  std::string s;
  for (std::size_t i = 0; i < fields.size(); ++i) s += (i ? std::string(1, sep) : "") + fields[i];
  return s;
}

// A CSV line with its field `col` replaced by edit(field).
void edit_field(std::string& line, std::size_t col, const std::function<std::string(const std::string&)>& edit) {
  auto f = split(line, ',');
  f[col] = edit(f[col]);
  line = join(f, ',');
}

// The small-config chain collect -> identify -> train -> export, one verb at
// a time, built once and shared by the tests that need a log or a blob.
struct Artifacts {
  TempDir t{"artifacts"};
  Run collect, identify, train, exported;
  Artifacts() {
    write_text(t / "small.toml", small_config_text());
    collect = adp(t, "collect --config small.toml --out log.csv");
    identify = adp(t, "identify --config small.toml --log log.csv --out identified.json");
    train = adp(t, "train --config small.toml --log log.csv --identified identified.json --out trained.json");
    exported =
        adp(t, "export --config small.toml --identified identified.json --trained trained.json --out params.bin");
  }
  fs::path operator/(const std::string& name) const { return t / name; }
};

const Artifacts& artifacts() {
  static const Artifacts a;
  return a;
}

// A config file in t, from text.
fs::path config(const TempDir& t, const std::string& text) {
  const fs::path p = t / "bad.toml";
  write_text(p, text);
  return p;
}

// Example 1's config with `from` replaced by `to` is refused by collect with
// one line naming bad.toml, the line on which `at` starts, and `says`.
void expect_edit_refused_at(const std::string& from, const std::string& to, const std::string& at,
                            const std::string& says) {
  TempDir t("edit");
  const std::string text = edit(example1_text(), from, to);
  config(t, text);
  expect_refused(t, "collect --config bad.toml --out log.csv",
                 {"bad.toml:" + std::to_string(line_starting(text, at)) + ":", says});
}

}  // namespace

// ------------------------------------------------------------------ configs

TEST_CASE("cli: malformed TOML is refused with its line") {
  expect_edit_refused_at("\ngamma = 0.35\n", "\ngamma = = 0.35\n", "gamma = = 0.35", "malformed TOML");
}

TEST_CASE("cli: a missing key is refused and named") {
  TempDir t("missing");
  config(t, edit(example1_text(), "\ngamma = 0.35\n", "\n"));
  expect_refused(t, "collect --config bad.toml --out log.csv", {"missing key 'cost.gamma'"});
}

TEST_CASE("cli: an unknown key is refused, named, with its line") {
  expect_edit_refused_at("n_star = 1000\n", "n_star = 1000\nbogus_key = 2\n", "bogus_key",
                         "unknown key 'cost.bogus_key'");
}

TEST_CASE("cli: gamma outside (0, 1] is refused") {
  for (const std::string g : {"0", "0.0", "1.5", "-0.35"})
    expect_edit_refused_at("\ngamma = 0.35\n", "\ngamma = " + g + "\n", "gamma = " + g + "\n",
                           "'cost.gamma' must be in (0, 1]");
}

TEST_CASE("cli: R that is not positive definite is refused") {
  for (const std::string r : {"[[-0.05]]", "[[0.0]]"}) {
    TempDir t("r");
    config(t, edit(example1_text(), "R = [[0.05]]", "R = " + r));
    expect_refused(t, "collect --config bad.toml --out log.csv", {"'cost.R' must be symmetric positive definite"});
  }
}

TEST_CASE("cli: a non-finite number where a finite one is meant is refused and named") {
  expect_edit_refused_at("\ngamma = 0.35\n", "\ngamma = inf\n", "gamma = inf", "'cost.gamma' must be a finite number");
  expect_edit_refused_at("report_only = [\"model_residual\"]",
                         "report_only = [\"model_residual\"]\nresidual_floor = inf", "residual_floor",
                         "'monitor.residual_floor' must be a finite number");
  expect_edit_refused_at("dead_zone = [{ preset = \"paper-linear\" }]",
                         "dead_zone = [{ preset = \"paper-linear\", b_r = nan }]", "dead_zone = [{",
                         "'actuator.dead_zone[0].b_r' must be a finite number");
  expect_edit_refused_at("x0 = [1.0, -1.0]", "x0 = [1.0, -inf]", "x0 = [1.0, -inf]",
                         "'run.x0' entries must be finite numbers");
}

TEST_CASE("cli: a wrong-size Q is refused") {
  TempDir t("q");
  config(t, edit(example1_text(), "Q = [[1.0, 0.0], [0.0, 1.0]]",
                 "Q = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]"));
  expect_refused(t, "collect --config bad.toml --out log.csv", {"'cost.Q' must be a 2x2"});
  TempDir t2("q-row");
  config(t2, edit(example1_text(), "Q = [[1.0, 0.0], [0.0, 1.0]]", "Q = [[1.0, 0.0], [0.0, 1.0, 2.0]]"));
  expect_refused(t2, "collect --config bad.toml --out log.csv", {"'cost.Q' has 3 entries, expected 2"});
}

TEST_CASE("cli: an unknown plant is refused and the known ones listed") {
  TempDir t("plant");
  config(t, edit(example1_text(), "model = \"example1\"", "model = \"no_such_plant\""));
  expect_refused(t, "collect --config bad.toml --out log.csv",
                 {"'plant.model' = 'no_such_plant' is not one of", "example1"});
}

TEST_CASE("cli: train.critic_weight_floor outside [0.001, 1e6] is refused") {
  for (const std::string f : {"0", "-1", "0.0001", "1e7"})
    expect_edit_refused_at("[train]\n", "[train]\ncritic_weight_floor = " + f + "\n", "critic_weight_floor",
                           "'train.critic_weight_floor' must be in [0.001, 1e6]");
  expect_edit_refused_at("[train]\n", "[train]\ncritic_weight_floor = nan\n", "critic_weight_floor",
                         "'train.critic_weight_floor' must be a finite number");
}

TEST_CASE("cli: a learning rate outside (0, 10) is refused with its key and line") {
  expect_edit_refused_at("critic_learning_rate = 0.05", "critic_learning_rate = 20", "critic_learning_rate",
                         "'train.critic_learning_rate' must be in (0, 10)");
}

TEST_CASE("cli: an unknown optimizer is refused") {
  TempDir t("optimizer");
  config(t, edit(example1_text(), "[train]\noptimizer = \"lm\"", "[train]\noptimizer = \"sgd\""));
  expect_refused(t, "collect --config bad.toml --out log.csv", {"'train.optimizer' = 'sgd' is not one of", "lm"});
}

TEST_CASE("cli: a fault that must hold the safe state cannot be made report-only") {
  TempDir t("report_only");
  config(t, edit(example1_text(), "report_only = [\"model_residual\"]", "report_only = [\"non_finite_state\"]"));
  expect_refused(
      t, "collect --config bad.toml --out log.csv",
      {"'monitor.report_only' = 'non_finite_state' is not one of: adaptation_limit, deadline_miss, model_residual"});
  config(t, edit(example1_text(), "report_only = [\"model_residual\"]",
                 "report_only = [\"model_residual\", \"model_residual\"]"));
  expect_refused(t, "collect --config bad.toml --out log.csv", {"'monitor.report_only' lists 'model_residual' twice"});
}

TEST_CASE("cli: a config file that does not exist is refused") {
  TempDir t("noconfig");
  expect_refused(t, "collect --config nowhere.toml --out log.csv", {"nowhere.toml"});
}

// ------------------------------------------------------------------ data logs

TEST_CASE("cli: data logs with a few bad rows are read, the rows skipped and counted") {
  const Artifacts& a = artifacts();
  REQUIRE(a.collect.code == 0);
  const std::vector<std::string> log = data_lines(read_text(a / "log.csv"));
  REQUIRE(log.size() == 1501);
  const std::string cfg = q(a / "small.toml");
  // Up to 5% of the rows may have a missing or non-finite field: NaN, inf, a
  // number out of range, text, an empty field, a short row.
  TempDir t("badrows");
  auto lines = log;
  const std::vector<std::string> bad{"nan", "inf", "1e999", "abc", ""};
  for (std::size_t i = 0; i < bad.size(); ++i) edit_field(lines[5 + 10 * i], i % 4, [&](auto&) { return bad[i]; });
  auto f = split(lines[77], ',');
  f.pop_back();
  lines[77] = join(f, ',');
  write_text(t / "some_bad.csv", join_lines(lines));
  const Run r = adp(t, "identify --config " + cfg + " --log some_bad.csv --out identified.json");
  INFO(r.err);
  REQUIRE(r.code == 0);
  const json id = json::parse(read_text(t / "identified.json"));
  const json& info = id.at("data_log");
  CHECK(info.at("rows").get<int>() == 1500);
  CHECK(info.at("rows_skipped").get<int>() == 6);
  CHECK_THAT(info.at("rows_skipped_examples")[0].get<std::string>(),
             Contains("line 6: field 1 ('x1') is 'nan', not a finite number"));
  CHECK_THAT(info.at("rows_skipped_examples")[1].get<std::string>(), Contains("line 16: field 2 ('x2') is 'inf'"));
  CHECK(id.at("model").at("train_samples").get<int>() + id.at("model").at("holdout_samples").get<int>() == 1494);
}

TEST_CASE("cli: a log the model cannot explain and an output offset each get a warning") {
  const Artifacts& a = artifacts();
  REQUIRE(a.collect.code == 0);
  const std::vector<std::string> log = data_lines(read_text(a / "log.csv"));
  const std::string cfg = q(a / "small.toml");
  TempDir t("warnings");
  // The clean log: no warning.
  const Run clean = adp(t, "identify --config " + cfg + " --log " + q(a / "log.csv") + " --out clean.json");
  REQUIRE(clean.code == 0);
  CHECK(clean.err.empty());
  // 2% of the rows with x1_next = 3, inside the fault envelope: more than the
  // 1% the model fit leaves out.
  auto glitched = log;
  for (std::size_t i = 1; i < glitched.size(); i += 50) edit_field(glitched[i], 4, [](auto&) { return "3.0"; });
  write_text(t / "glitched.csv", join_lines(glitched));
  const Run g = adp(t, "identify --config " + cfg + " --log glitched.csv --out g.json");
  INFO(g.err);
  CHECK(g.code == 0);
  CHECK(count_lines(g.err) == 1);
  CHECK_THAT(g.err, Contains("adp: warning: glitched.csv: the model network's held-out error is") &&
                        Contains("a controller learnt from it will be poor"));
  // A noisy output read 0.02 high everywhere.
  auto offset = log;
  for (std::size_t i = 1; i < offset.size(); ++i)
    edit_field(offset[i], 3, [&](const std::string& u) {
      return std::to_string(std::stod(u) + 0.02 + 0.01 * std::sin(37.0 * static_cast<double>(i)));
    });
  write_text(t / "offset.csv", join_lines(offset));
  const Run o = adp(t, "identify --config " + cfg + " --log offset.csv --out o.json");
  INFO(o.err);
  CHECK(o.code == 0);
  CHECK(count_lines(o.err) == 1);
  CHECK_THAT(o.err,
             Contains("adp: warning: offset.csv: u1 averages 0.02") && Contains("an offset of the output sensor"));
  // An output sensor that reads 0 below 0.03 on an exact log: the exact
  // path's breakpoints are where it starts reading (0.13), one warning per
  // edge names the jump and the edge the sides point to (0.1, the truth).
  auto blind = log;
  for (std::size_t i = 1; i < blind.size(); ++i)
    edit_field(blind[i], 3, [](const std::string& u) { return std::abs(std::stod(u)) < 0.03 ? "0" : u; });
  write_text(t / "blind.csv", join_lines(blind));
  const Run b = adp(t, "identify --config " + cfg + " --log blind.csv --out b.json");
  INFO(b.err);
  CHECK(b.code == 0);
  CHECK(count_lines(b.err) == 2);
  CHECK_THAT(b.err, Contains("adp: warning: blind.csv: u1 jumps from 0 to -0.03") &&
                        Contains("at the left edge of the band") &&
                        Contains("about -0.1 if the side goes on straight") &&
                        Contains("at the right edge of the band") &&
                        Contains("about 0.1 if the side goes on straight") && Contains("reads 0 below about 0.03"));
  // The episode column renamed t and frozen at one value (a logger's clock
  // that stopped).
  auto frozen = log;
  frozen[0] = edit(frozen[0], "episode", "t");
  for (std::size_t i = 1; i < frozen.size(); ++i) edit_field(frozen[i], 6, [](auto&) { return "12.5"; });
  write_text(t / "frozen.csv", join_lines(frozen));
  const Run f = adp(t, "identify --config " + cfg + " --log frozen.csv --out f.json");
  INFO(f.err);
  CHECK(f.code == 0);
  CHECK(count_lines(f.err) == 1);
  CHECK_THAT(f.err, Contains("adp: warning: frozen.csv: t does not rise from one row to the next in 1499 of 1499 "
                             "pairs of rows") &&
                        Contains("taken as runs of their own"));
}

TEST_CASE("cli: data logs that cannot be read are refused with the file, the line and the reason") {
  const Artifacts& a = artifacts();
  REQUIRE(a.collect.code == 0);
  const std::vector<std::string> log = data_lines(read_text(a / "log.csv"));
  REQUIRE(log.size() == 1501);
  const std::string cfg = q(a / "small.toml");
  const auto refused = [&](const std::string& tag, const std::vector<std::string>& lines,
                           const std::vector<std::string>& mentions) {
    TempDir t(tag);
    write_text(t / "bad.csv", join_lines(lines));
    expect_refused(t, "identify --config " + cfg + " --log bad.csv --out identified.json", mentions);
  };
  SECTION("more than 5% bad rows: the count and the first lines") {
    auto lines = log;
    for (std::size_t i = 1; i <= 80; ++i) edit_field(lines[10 * i], 2, [](auto&) { return "nan"; });
    refused("many", lines, {"bad.csv", "80 of 1500 data rows (5.3%)", "at most 5%", "line 11: field 3 ('v1')"});
  }
  SECTION("a header without a needed column names it") {
    auto lines = log;
    lines[0] = "x1,x2,v1,u1,x1_next,x2next,episode";
    refused("header", lines, {"bad.csv:1:", "no column 'x2_next'", "x1,x2,v1,u1,x1_next,x2_next"});
  }
  SECTION("a column named twice") {
    auto lines = log;
    lines[0] = "x1,x2,v1,u1,x1_next,x2_next,x1";
    refused("twice", lines, {"bad.csv:1:", "column 'x1' is named twice (columns 1 and 7)"});
  }
  SECTION("dimensions that differ from the config's, naming both") {
    auto lines = log;
    lines[0] = "x1,x2,v1,u1,x1_next,x2_next,x3";
    refused("dims", lines, {"bad.csv:1:", "the data log has n=3 m=1", "x1,x2,x3", "the config's plant n=2 m=1"});
    lines[0] = "x1,x2,v1,u1,x1_next,x2_next,v2";
    refused("dims2", lines, {"bad.csv:1:", "the data log has n=2 m=2", "the config's plant n=2 m=1"});
  }
  SECTION("too few transitions") {
    const std::vector<std::string> lines(log.begin(), log.begin() + 51);
    refused("few", lines, {"bad.csv", "50 transitions, at least 100 needed"});
  }
  SECTION("an empty file, or only comments") { refused("empty", {"# adp collect", ""}, {"bad.csv", "empty data log"}); }
}

TEST_CASE("cli: train refuses a log too short for train.samples plus the held-out fifth") {
  const Artifacts& a = artifacts();
  REQUIRE(a.collect.code == 0);
  const std::vector<std::string> log = data_lines(read_text(a / "log.csv"));
  TempDir t("trainfew");
  const std::vector<std::string> lines(log.begin(), log.begin() + 301);
  write_text(t / "short.csv", join_lines(lines));
  expect_refused(t,
                 "train --config " + q(a / "small.toml") + " --log short.csv --identified " + q(a / "identified.json") +
                     " --out trained.json",
                 {"300 rows", "360"});
}

TEST_CASE("cli: dead-zone data that is not monotone is refused") {
  const Artifacts& a = artifacts();
  REQUIRE(a.collect.code == 0);
  auto lines = data_lines(read_text(a / "log.csv"));
  // The row whose command is nearest 0: inside the band (|v| < 0.1), u = 0.
  std::size_t at = 0;
  double best = 1e9;
  for (std::size_t i = 1; i < lines.size(); ++i) {
    const double v = std::stod(split(lines[i], ',')[2]);
    if (std::abs(v) < best) {
      best = std::abs(v);
      at = i;
    }
  }
  REQUIRE(best < 0.05);
  auto f = split(lines[at], ',');
  REQUIRE(std::stod(f[3]) == 0.0);
  f[3] = "0.05";  // u > 0 for a command inside the dead band
  lines[at] = join(f, ',');
  TempDir t("monotone");
  write_text(t / "bad.csv", join_lines(lines));
  // The row is named by its line (the header is line 1).
  const std::string line = "line " + std::to_string(at + 1) + " (v1 = ";
  expect_refused(t, "identify --config " + q(a / "small.toml") + " --log bad.csv --out identified.json",
                 {"dead-zone data is not monotone", "channel 0", line, "u1 = 0.05) of bad.csv",
                  "a glitch of the output reading would explain it (fix or delete that row)"});
  // At the lowest command of the log, where the rows below it are too few
  // to bound it: named alone, not its good neighbours.
  auto low = data_lines(read_text(a / "log.csv"));
  std::size_t lowest = 1;
  for (std::size_t i = 1; i < low.size(); ++i)
    if (std::stod(split(low[i], ',')[2]) < std::stod(split(low[lowest], ',')[2])) lowest = i;
  auto g = split(low[lowest], ',');
  g[3] = "1.9";
  low[lowest] = join(g, ',');
  write_text(t / "low.csv", join_lines(low));
  expect_refused(t, "identify --config " + q(a / "small.toml") + " --log low.csv --out identified.json",
                 {"; line " + std::to_string(lowest + 1) + " (v1 = ", "u1 = 1.9) of low.csv is far",
                  "fix or delete that row"});
  // A glitch far outside the output's range: the fit's complaint is of a
  // slope far from it, the row is named all the same.
  f[3] = "50";
  lines[at] = join(f, ',');
  write_text(t / "far.csv", join_lines(lines));
  expect_refused(t, "identify --config " + q(a / "small.toml") + " --log far.csv --out identified.json",
                 {"dead-zone data is not monotone", line, "u1 = 50) of far.csv", "fix or delete that row"});
}

TEST_CASE("cli: a glitch of one input is not named for a refusal of another") {
  TempDir t("twoinputs");
  const std::string two = q(source_dir() / "configs" / "twoinput.toml");
  REQUIRE(adp(t, "collect --config " + two + " --samples 1500 --out log.csv").code == 0);
  auto lines = data_lines(read_text(t / "log.csv"));
  const std::vector<std::string> header = split(lines[0], ',');
  const auto column = [&](const std::string& name) {
    return static_cast<std::size_t>(std::find(header.begin(), header.end(), name) - header.begin());
  };
  const std::size_t v1 = column("v1"), u1 = column("u1"), u2 = column("u2");
  REQUIRE(u2 < header.size());
  // u1 really falls above v1 = 0.5 (the first input, refused first); one u2
  // reading is off by 0.5.
  for (std::size_t i = 1; i < lines.size(); ++i) {
    auto f = split(lines[i], ',');
    const double v = std::stod(f[v1]);
    if (v > 0.5) f[u1] = std::to_string(0.4 - 0.5 * (v - 0.5));
    if (i == 5) f[u2] = std::to_string(std::stod(f[u2]) + 0.5);
    lines[i] = join(f, ',');
  }
  write_text(t / "bad.csv", join_lines(lines));
  const Run r = adp(t, "identify --config " + two + " --log bad.csv --out identified.json");
  check_refused(r, {"dead-zone data is not monotone", "dead-zone channel 0"});
  CHECK_THAT(r.err, !Contains("(v2 = ") && !Contains("fix or delete"));
  // The u2 glitch alone is named, on its own input.
  auto glitch = data_lines(read_text(t / "log.csv"));
  auto g = split(glitch[5], ',');
  g[u2] = std::to_string(std::stod(g[u2]) + 0.5);
  glitch[5] = join(g, ',');
  write_text(t / "glitch.csv", join_lines(glitch));
  const Run only = adp(t, "identify --config " + two + " --log glitch.csv --out identified.json");
  check_refused(only, {"dead-zone channel 1 (v2, u2)", "; line 6 (v2 = ", "fix or delete that row"});
  // u1 off by 1 at a command of 1 or more: the fit of the exact side cannot
  // follow it and came out monotone all the same (exit 0, a useless
  // dead-zone); it is refused, the row named.
  // (The config's own 6000 samples: on this log the fit of u1's side stays
  // monotone; its row 9 after the header has v1 = 1.2189.)
  REQUIRE(adp(t, "collect --config " + two + " --out full.csv").code == 0);
  auto far = data_lines(read_text(t / "full.csv"));
  const std::size_t at = 8;
  REQUIRE(std::stod(split(far[at], ',')[v1]) > 1.0);
  auto h = split(far[at], ',');
  h[u1] = std::to_string(std::stod(h[u1]) + 1.0);
  far[at] = join(h, ',');
  write_text(t / "far.csv", join_lines(far));
  const Run missed = adp(t, "identify --config " + two + " --log far.csv --out identified.json");
  check_refused(missed,
                {"dead-zone channel 0 (v1, u1): its outputs look exact", "not the outputs of one smooth dead-zone",
                 "; line " + std::to_string(at + 1) + " (v1 = 1.21886"});
}

TEST_CASE("cli: a dead-zone that really falls is refused without naming a row") {
  const Artifacts& a = artifacts();
  REQUIRE(a.collect.code == 0);
  auto lines = data_lines(read_text(a / "log.csv"));
  // Every output above v = 0.5 falls as v rises: no few rows explain that.
  for (std::size_t i = 1; i < lines.size(); ++i) {
    auto f = split(lines[i], ',');
    const double v = std::stod(f[2]);
    if (v > 0.5) f[3] = std::to_string(0.4 - 0.5 * (v - 0.5));
    lines[i] = join(f, ',');
  }
  TempDir t("falls");
  write_text(t / "bad.csv", join_lines(lines));
  const Run r = adp(t, "identify --config " + q(a / "small.toml") + " --log bad.csv --out identified.json");
  check_refused(r, {"dead-zone data is not monotone"});
  CHECK_THAT(r.err, !Contains("fix or delete"));
}

TEST_CASE("cli: swapped v and u columns, and an output of reversed sign, are refused and named") {
  const Artifacts& a = artifacts();
  REQUIRE(a.collect.code == 0);
  auto lines = data_lines(read_text(a / "log.csv"));
  SECTION("v and u swapped in the header") {
    lines[0] = "x1,x2,u1,v1,x1_next,x2_next,episode";
    TempDir t("swapped");
    write_text(t / "bad.csv", join_lines(lines));
    expect_refused(t, "identify --config " + q(a / "small.toml") + " --log bad.csv --out identified.json",
                   {"channel 0 (v1, u1): its commands span only", "are the v and u columns swapped?"});
  }
  SECTION("u read with the wrong sign") {
    for (std::size_t i = 1; i < lines.size(); ++i)
      edit_field(lines[i], 3,
                 [](const std::string& u) { return u == "0" ? u : (u[0] == '-' ? u.substr(1) : "-" + u); });
    TempDir t("sign");
    write_text(t / "bad.csv", join_lines(lines));
    expect_refused(t, "identify --config " + q(a / "small.toml") + " --log bad.csv --out identified.json",
                   {"dead-zone data is not monotone", "channel 0", "is its sign reversed?"});
  }
}

// ------------------------------------------------------------------ blobs

TEST_CASE("cli: blobs that do not fit or are damaged are refused with the reason") {
  const Artifacts& a = artifacts();
  REQUIRE(a.exported.code == 0);
  const std::string blob = read_text(a / "params.bin");
  REQUIRE(blob.size() > 200);
  const std::string cfg = q(a / "small.toml");

  SECTION("an example1 blob under the twoinput config") {
    TempDir t("shape");
    write_text(t / "params.bin", blob);
    const std::string two = q(source_dir() / "configs" / "twoinput.toml");
    expect_refused(t, "sil --config " + two + " --params params.bin --csv t.csv --json s.json",
                   {"parameter blob has n=2 m=1", "config's plant n=2 m=2"});
    expect_refused(t, "verify --config " + two + " --params params.bin --json v.json", {"parameter blob has n=2 m=1"});
  }
  SECTION("a truncated blob") {
    TempDir t("truncated");
    write_text(t / "params.bin", blob.substr(0, blob.size() - 40));
    expect_refused(t, "sil --config " + cfg + " --params params.bin --csv t.csv --json s.json",
                   {"parameter blob refused", "length does not match header"});
    write_text(t / "params.bin", blob.substr(0, 10));
    expect_refused(t, "sil --config " + cfg + " --params params.bin --csv t.csv --json s.json",
                   {"parameter blob refused", "too short"});
  }
  SECTION("one flipped bit in the payload") {
    TempDir t("flipped");
    std::string bad = blob;
    bad[bad.size() / 2] = static_cast<char>(bad[bad.size() / 2] ^ 0x08);
    write_text(t / "params.bin", bad);
    expect_refused(t, "sil --config " + cfg + " --params params.bin --csv t.csv --json s.json",
                   {"parameter blob refused", "CRC mismatch"});
  }
  SECTION("one flipped bit in the magic") {
    TempDir t("magic");
    std::string bad = blob;
    bad[0] = static_cast<char>(bad[0] ^ 0x01);
    write_text(t / "params.bin", bad);
    expect_refused(t, "sil --config " + cfg + " --params params.bin --csv t.csv --json s.json",
                   {"parameter blob refused", "bad magic"});
  }
}

// ------------------------------------------------------------------ options

TEST_CASE("cli: bad options and verbs are refused") {
  const Artifacts& a = artifacts();
  REQUIRE(a.exported.code == 0);
  const std::string cfg = q(a / "small.toml"), params = q(a / "params.bin");
  TempDir t("options");
  expect_refused(t, "collect --config " + cfg + " --out log.csv --bogus-option", {"--bogus-option"});
  expect_refused(t, "frobnicate --config " + cfg, {"unknown verb 'frobnicate'", "collect"});
  expect_refused(t, "", {"subcommand is required"});
  expect_refused(t, "collect --config " + cfg, {"--out", "required"});
  expect_refused(t, "collect --out log.csv", {"--config", "required"});
  expect_refused(t, "sil --config " + cfg, {"--params", "required"});
  expect_refused(t, "identify --config " + cfg + " --log missing.csv --out identified.json", {"missing.csv"});
  expect_refused(t, "collect --config " + cfg + " --out log.csv --samples 3",
                 {"--samples: 3 is outside [100, 10000000]"});
  // Integer options: the value and the bounds as numbers of normal length,
  // nothing saturated or rounded.
  for (const std::string& seed : {"-1", "99999999999999999999", "1e308", "1.5"}) {
    const Run r = adp(t, "collect --config " + cfg + " --out log.csv --seed " + seed);
    check_refused(r, {"--seed"});
    CHECK(r.err.size() < 120);
    CHECK(!fs::exists(t.dir() / "log.csv"));
  }
  expect_refused(t, "collect --config " + cfg + " --out log.csv --seed -1", {"--seed: -1 is outside [0, "});
  expect_refused(t, "collect --config " + cfg + " --out log.csv --seed 99999999999999999999",
                 {"--seed: '99999999999999999999' is outside [0, "});
  expect_refused(t, "collect --config " + cfg + " --out log.csv --seed 1.5", {"--seed: 1.5 is not a whole number"});
  expect_refused(t, "collect --config " + cfg + " --out log.csv --samples 1e3",
                 {"--samples: '1e3' is not written in decimal digits (write 1000)"});
  expect_refused(t, "sil --config " + cfg + " --params " + params + " --seed 18446744073709551616",
                 {"--seed: '18446744073709551616' is outside [0, "});
  expect_refused(t, "sil --config " + cfg + " --params " + params + " --warmup 0x10",
                 {"--warmup: '0x10' is not written in decimal digits (write 16)"});
  expect_refused(t, "sil --config " + cfg + " --params " + params + " --x0 1,2,3 --csv t.csv --json s.json",
                 {"--x0", "expected 2 values, got 3"});
  expect_refused(t, "sil --config " + cfg + " --params " + params + " --x0 1 --csv t.csv", {"--x0", "expected 2"});
  expect_refused(t, "sil --config " + cfg + " --params " + params + " --x0 1,abc --csv t.csv --json s.json",
                 {"--x0", "'1,abc'", "not a comma-separated list of numbers"});
  expect_refused(t, "sil --config " + cfg + " --params " + params + " --x0 1,nan --csv t.csv", {"--x0", "finite"});
  expect_refused(t, "sil --config " + cfg + " --params " + params + " --x0 0x1,0 --json s.json",
                 {"--x0", "'0x1,0'", "not a comma-separated list of numbers"});
  expect_refused(t, "sil --config " + cfg + " --params " + params + " --x0 '' --json s.json",
                 {"--x0", "the list is empty"});
  // Spaces around the numbers are fine, either side.
  CHECK(adp(t, "sil --config " + cfg + " --params " + params + " --x0 '1,-1 ' --steps 2 --json s.json").code == 0);
  CHECK(adp(t, "sil --config " + cfg + " --params " + params + " --x0 ' 1, -1' --steps 2 --json s.json").code == 0);
  expect_refused(t, "verify --config " + cfg + " --params " + params + " --x0 0.5 --json v.json",
                 {"--x0", "expected 2 values, got 1"});
}

TEST_CASE("cli: --help works for the program and every verb") {
  TempDir t("help");
  const Run top = adp(t, "--help");
  REQUIRE(top.code == 0);
  CHECK(top.err.empty());
  // Every verb the program lists under "Subcommands:", which must include the data flow's.
  std::vector<std::string> verbs;
  bool in_list = false;
  for (const auto& line : csv_lines(top.out)) {
    if (line.rfind("Subcommands:", 0) == 0) {
      in_list = true;
      continue;
    }
    if (!in_list || line.size() < 3 || line[0] != ' ' || line[2] == ' ') continue;
    verbs.push_back(split(line.substr(2), ' ')[0]);
  }
  for (const std::string want : {"collect", "identify", "train", "export", "sil", "verify", "run"}) {
    INFO("verb " << want);
    CHECK(std::find(verbs.begin(), verbs.end(), want) != verbs.end());
  }
  for (const auto& verb : verbs) {
    INFO("adp " << verb << " --help");
    const Run r = adp(t, verb + " --help");
    CHECK(r.code == 0);
    CHECK(r.err.empty());
    CHECK_THAT(r.out, Contains("--help"));
    // Every verb reads a scenario config but inspect, which reads a blob alone, and the link's verbs, which
    // talk to a running firmware.
    CHECK_THAT(r.out, Contains(verb == "inspect"                       ? "params TEXT:FILE REQUIRED"
                               : verb == "monitor" || verb == "update" ? "--connect"
                                                                       : "--config"));
  }
  CHECK(t.files().empty());
}

// ------------------------------------------------------------------ good path

TEST_CASE("cli: the good path, one verb at a time") {
  const Artifacts& a = artifacts();
  for (const Run* r : {&a.collect, &a.identify, &a.train, &a.exported}) {
    INFO("stdout: " << r->out << "\nstderr: " << r->err);
    REQUIRE(r->code == 0);
    CHECK(r->err.empty());
  }

  // collect: the header and the row count asked for.
  const auto log = csv_lines(read_text(a / "log.csv"));
  REQUIRE(log.size() == 1502);
  CHECK_THAT(log[0], StartsWith("# adp collect: config example1, settings "));
  CHECK(log[1] == "x1,x2,v1,u1,x1_next,x2_next,episode");
  CHECK(split(log[2], ',').size() == 7);

  // identify and train: JSON with what the next verbs read.
  const json id = json::parse(read_text(a / "identified.json"));
  REQUIRE(id.at("dead_zone").size() == 1);
  CHECK(id.at("dead_zone")[0].at("b_l").get<double>() == Approx(-0.1).margin(0.02));
  CHECK(id.at("dead_zone")[0].at("b_r").get<double>() == Approx(0.1).margin(0.02));
  CHECK(id.at("model").at("holdout_samples").get<int>() == 300);  // identify.holdout 0.2 of 1500
  const json tr = json::parse(read_text(a / "trained.json"));
  CHECK(tr.at("iterations").get<int>() == 5);
  CHECK(tr.at("history").size() == 5);

  // export: the blob and the header beside it.
  CHECK(fs::file_size(a / "params.bin") > 0);
  CHECK_THAT(read_text(a / "params_example1.hpp"), Contains("kParams["));
  CHECK(a.t.files() == std::set<std::string>{"small.toml", "log.csv", "identified.json", "trained.json", "params.bin",
                                             "params_example1.hpp"});

  // sil
  TempDir t("sil");
  const std::string cfg = q(a / "small.toml"), params = q(a / "params.bin");
  const Run sil = adp(t, "sil --config " + cfg + " --params " + params + " --csv traj.csv --json sil.json");
  INFO("sil stderr: " << sil.err);
  REQUIRE(sil.code == 0);
  const auto traj = data_lines(read_text(t / "traj.csv"));
  REQUIRE(traj.size() == 201);  // header + run.steps rows
  // The contract's columns, then the utility, the critic and the cost-to-go per tick.
  CHECK(traj[0] == "k,x1,x2,v,u,utility,critic_value,cost_to_go");
  CHECK(split(traj[1], ',')[0] == "0");
  CHECK(split(traj[200], ',')[0] == "199");
  const json sj = json::parse(read_text(t / "sil.json"));
  REQUIRE(sj.contains("discounted_cost"));
  CHECK(sj.at("discounted_cost").get<double>() > 0.0);
  {
    const double gamma = sj.at("gamma").get<double>();
    double to_go = 0.0;
    for (std::size_t k = 200; k >= 1; --k) {
      const auto f = split(traj[k], ',');
      REQUIRE(f.size() == 8);
      const double utility = std::stod(f[5]), critic = std::stod(f[6]), cost_to_go = std::stod(f[7]);
      CHECK(utility >= 0.0);
      CHECK(std::isfinite(critic));
      to_go = utility + gamma * to_go;
      CHECK(cost_to_go == Approx(to_go).epsilon(1e-12));
    }
    // The first tick's cost-to-go is the run's discounted cost.
    CHECK(to_go == Approx(sj.at("discounted_cost").get<double>()).epsilon(1e-12));
  }
  REQUIRE(sj.at("final_state").size() == 2);
  // The state has moved towards the origin from x0 = [1, -1].
  const double xf = std::hypot(sj["final_state"][0].get<double>(), sj["final_state"][1].get<double>());
  CHECK(xf < std::sqrt(2.0));

  // sil with another x0 and step count
  const Run sil2 = adp(t, "sil --config " + cfg + " --params " + params + " --x0 0.5,0.25 --steps 10 --csv t10.csv");
  REQUIRE(sil2.code == 0);
  const auto t10 = data_lines(read_text(t / "t10.csv"));
  REQUIRE(t10.size() == 11);
  CHECK(std::stod(split(t10[1], ',')[1]) == 0.5);
  CHECK(std::stod(split(t10[1], ',')[2]) == 0.25);

  // verify with a grid
  const Run ver = adp(t, "verify --config " + cfg + " --params " + params + " --grid 2 --json verify.json");
  INFO("verify stderr: " << ver.err);
  REQUIRE(ver.code == 0);
  const json vj = json::parse(read_text(t / "verify.json"));
  REQUIRE(vj.at("points").size() == 1);
  const json& p = vj["points"][0];
  for (const char* key : {"x0", "optimal_cost", "zero_control_cost", "policy_cost", "critic_value",
                          "optimal_first_control", "policy_first_control"}) {
    INFO("key " << key);
    CHECK(p.contains(key));
  }
  CHECK(p.at("x0") == json::array({1.0, -1.0}));
  CHECK(p.at("optimal_cost").get<double>() > 0.0);
  CHECK(p.at("policy_cost").get<double>() >= p.at("optimal_cost").get<double>() * (1.0 - 1e-9));
  CHECK(p.at("optimal_first_control").size() == 1);
  CHECK(p.at("policy_first_control").size() == 1);
  REQUIRE(vj.contains("eta"));
  REQUIRE(vj.at("eta").is_number());
  CHECK(vj.at("eta").get<double>() > 0.9);
  CHECK(vj.at("eta").get<double>() <= 1.0 + 1e-9);
  REQUIRE(vj.at("grid").at("points").size() == 4);
  for (const json& gp : vj["grid"]["points"]) CHECK(gp.contains("optimal_cost"));

  std::printf("cli good path: V*(x0) = %.6f, Jpi = %.6f, eta(2x2) = %.5f\n", p["optimal_cost"].get<double>(),
              p["policy_cost"].get<double>(), vj["eta"].get<double>());
  CHECK(t.files() == std::set<std::string>{"traj.csv", "sil.json", "t10.csv", "verify.json"});
}

TEST_CASE("cli: log kinds, excitation, a closed loop on a blob, coverage in verify, verbs that need a simulator") {
  const Artifacts& a = artifacts();
  REQUIRE(a.exported.code == 0);
  const std::string cfg = q(a / "small.toml");
  TempDir t("logkinds");
  SECTION("excite writes commands within the limits and the coverage they reach from rest") {
    const Run r = adp(t, "excite --config " + cfg + " --ticks 3000 --out commands.csv --json excite.json");
    INFO(r.err);
    REQUIRE(r.code == 0);
    CHECK_THAT(r.out, Contains("of the training envelope"));
    CHECK_THAT(read_text(t / "commands.csv"), StartsWith("# adp excite: config example1, settings "));
    const auto lines = data_lines(read_text(t / "commands.csv"));
    REQUIRE(lines.size() == 3001);
    CHECK(lines[0] == "k,v1");
    double lo = 1e9, hi = -1e9;
    int switches = 0;
    for (std::size_t i = 1; i < lines.size(); ++i) {
      const double v = std::stod(split(lines[i], ',')[1]);
      lo = std::min(lo, v);
      hi = std::max(hi, v);
      if (i > 1 && lines[i].substr(lines[i].find(',')) != lines[i - 1].substr(lines[i - 1].find(','))) ++switches;
    }
    CHECK(lo >= -2.1);
    CHECK(hi <= 2.1);
    CHECK(lo < -1.9);  // levels stratified over the range: both ends reached
    CHECK(hi > 1.9);
    CHECK(switches > 3000 / 40);  // holds of 5 to 40 ticks
    const json e = json::parse(read_text(t / "excite.json"));
    CHECK(e.at("coverage").at("share").get<double>() > 0.0);
    CHECK(e.at("provenance").at("made_by") == "adp excite");
    const Run again = adp(t, "excite --config " + cfg + " --ticks 3000 --out again.csv");
    CHECK(read_text(t / "again.csv") == read_text(t / "commands.csv"));
    // Its outputs are checked like every verb's: never over an input, over
    // a file adp did not make only with --force.
    write_text(t / "mine.csv", "k,v1\n0,0\n");
    expect_refused(t, "excite --config " + cfg + " --ticks 10 --out mine.csv", {"--out", "mine.csv", "--force"});
    CHECK(read_text(t / "mine.csv") == "k,v1\n0,0\n");
    expect_refused(t, "excite --config " + cfg + " --ticks 10 --out " + cfg, {"--out", "--config"});
    CHECK(adp(t, "excite --config " + cfg + " --ticks 10 --out commands.csv").code == 0);
  }
  SECTION("a closed-loop log under the firmware controller on a blob, plus dither") {
    write_text(t / "closed.toml",
               "[collect]\nmode = \"closed_loop\"\ncontroller = \"blob\"\nparams = " + q(a / "params.bin") +
                   "\ndither = 0.5\nsamples = 600\nepisode_length = 100\n"
                   "sensor_noise = 1e-3\noutput_noise = 1e-2\n");
    const Run r = adp(t, "collect --config " + cfg + " --collect closed.toml --out closed.csv");
    INFO(r.err);
    REQUIRE(r.code == 0);
    CHECK_THAT(r.out, Contains("closed_loop"));
    const auto lines = data_lines(read_text(t / "closed.csv"));
    REQUIRE(lines.size() == 601);
    CHECK(lines[0] == "x1,x2,v1,u1,x1_next,x2_next,episode");
    // Consecutive rows of an episode share the reading: x_next of one is x of the next.
    const auto f1 = split(lines[1], ','), f2 = split(lines[2], ',');
    CHECK(f1[4] == f2[0]);
    CHECK(f1[6] == f2[6]);
    // A file that is no blob: refused naming it.
    write_text(t / "notablob.bin", "not a blob at all, but long enough to have a header\n");
    write_text(t / "badblob.toml",
               "[collect]\nmode = \"closed_loop\"\ncontroller = \"blob\"\nparams = \"notablob.bin\"\n");
    expect_refused(t, "collect --config " + cfg + " --collect badblob.toml --out x.csv",
                   {"notablob.bin: parameter blob refused"});
    write_text(t / "noblob.toml", "[collect]\nmode = \"closed_loop\"\ncontroller = \"blob\"\n");
    expect_refused(t, "collect --config " + cfg + " --collect noblob.toml --out x.csv",
                   {"noblob.toml", "controller = \"blob\" needs 'collect.params'"});
    write_text(t / "badkey.toml", "[collect]\nmode = \"trajectory\"\nsensor_nois = 1e-3\n");
    expect_refused(t, "collect --config " + cfg + " --collect badkey.toml --out x.csv",
                   {"badkey.toml", "unknown key 'collect.sensor_nois'"});
    // A quantiser step that would divide the readings into infinities.
    write_text(t / "tiny.toml", "[collect]\nmode = \"trajectory\"\nsensor_resolution = 1e-320\n");
    expect_refused(t, "collect --config " + cfg + " --collect tiny.toml --out x.csv",
                   {"tiny.toml", "'collect.sensor_resolution' must be 0 or in [1e-12, 1e6]"});
    CHECK(!fs::exists(t / "x.csv"));
  }
  SECTION("verify --identified marks the grid states outside the log's coverage") {
    const Run r = adp(t, "verify --config " + cfg + " --params " + q(a / "params.bin") + " --grid 3 --identified " +
                             q(a / "identified.json") + " --json v.json");
    INFO(r.err);
    REQUIRE(r.code == 0);
    const json v = json::parse(read_text(t / "v.json"));
    CHECK(v.at("coverage_known").get<bool>());
    const json& g = v.at("grid");
    CHECK(g.at("covered").at("points").get<int>() + g.at("uncovered").at("points").get<int>() == 9);
    for (const json& p : g.at("points")) {
      CHECK(p.at("covered").is_boolean());
      CHECK(p.at("bounded").is_boolean());
    }
  }
  SECTION("without a simulator, the verbs that need one say so") {
    std::string text = small_config_text();
    text = edit(text, "model = \"example1\"", "states = 2\ninputs = 1");
    text = edit(text, "dead_zone = [{ preset = \"paper-linear\" }]\n", "");
    write_text(t / "nosim.toml", text);
    for (const std::string& verb :
         std::vector<std::string>{"collect --out x.csv", "sil --params " + q(a / "params.bin"),
                                  "verify --params " + q(a / "params.bin"), "run --out r"})
      expect_refused(t, verb.substr(0, verb.find(' ')) + " --config nosim.toml" + verb.substr(verb.find(' ')),
                     {"needs the config's simulator ([plant] model)", "nosim.toml names none"});
    std::string both = edit(small_config_text(), "model = \"example1\"", "model = \"example1\"\nstates = 2");
    write_text(t / "both.toml", both);
    expect_refused(t, "collect --config both.toml --out x.csv", {"both.toml", "'plant.states' and 'plant.inputs'"});
  }
}

TEST_CASE("cli: robustness, drift without retraining and retraining on an unseen dead-zone") {
  const Artifacts& a = artifacts();
  REQUIRE(a.exported.code == 0);
  const std::string cfg = q(a / "small.toml"), params = q(a / "params.bin");
  TempDir t("robustness");
  expect_refused(t, "robustness --config " + cfg + " --params " + params + " --retrain -1", {"--retrain"});
  expect_refused(t, "robustness --config " + cfg + " --params missing.bin", {"missing.bin"});
  expect_refused(t, "robustness --config " + cfg + " --params " + params + " --long-steps 0", {"--long-steps"});
  expect_refused(t, "robustness --config " + cfg + " --params " + params + " --settle 0", {"--settle"});
  expect_refused(t, "robustness --config " + cfg + " --params " + params + " --noise-ticks 5000 --json n.json",
                 {"--noise-ticks", "adaptive blob"});
  expect_refused(t, "robustness --config " + cfg + " --params " + params + " --settle 50 --json n.json",
                 {"--settle", "adaptive blob"});
  expect_refused(t, "robustness --config " + cfg + " --params " + params + " --ramp 50 --json n.json",
                 {"--ramp", "adaptive blob"});
  // A band so wide that +30% leaves the command limits: said before any case runs.
  write_text(t / "wide.toml", edit(read_text(a / "small.toml"), "dead_zone = [{ preset = \"paper-linear\" }]",
                                   "dead_zone = [{ b_l = -2.0, b_r = 2.0 }]"));
  expect_refused(t, "robustness --config wide.toml --params " + params + " --force --json w.json",
                 {"the drift case 'b_l +30%' gives input 1 a dead-zone band [-2.6, 2]", "command limits [-2.1, 2.1]"});
  fs::remove(t / "wide.toml");
  CHECK(t.files().empty());

  const Run r = adp(t, "robustness --config " + cfg + " --params " + params +
                           " --long-steps 300 --retrain 1 --seed 5 --json r.json");
  INFO("stdout: " << r.out << "\nstderr: " << r.err);
  REQUIRE(r.code == 0);
  const json j = json::parse(read_text(t / "r.json"));
  const json& cases = j.at("drift").at("cases");
  REQUIRE(cases.size() == 15);
  CHECK(cases[0].at("case") == "nominal");
  for (const char* run : {"control_law", "shipped"}) {
    CHECK(cases[0].at(run).at("cost_rise").get<double>() == 0.0);
    for (const json& k : cases) {
      INFO(k.at("case").get<std::string>() << " " << run);
      const json& v = k.at(run);
      CHECK(std::isfinite(v.at("cost_rise").get<double>()));
      CHECK(v.at("gap").get<double>() >= -1e-9);  // V* of the drifted plant: no controller beats it
      // Bounded implies finite; a state beyond the largest envelope bound is not bounded.
      const double widest = std::max(std::abs(j["drift"]["envelope_min"][0].get<double>()),
                                     std::abs(j["drift"]["envelope_max"][0].get<double>()));
      if (v.at("bounded").get<bool>()) CHECK(v.at("max_abs_state").is_number());
      if (v.at("max_abs_state").is_null() || v.at("max_abs_state").get<double>() > 2.0 * widest)
        CHECK(!v.at("bounded").get<bool>());
    }
  }
  // The drifted actuator really is another one: the breakpoint cases move
  // the cost, and as shipped the monitors see it (they are opened for the
  // control law alone).
  CHECK(cases[4].at("case") == "b_r +30%");
  CHECK(cases[4].at("control_law").at("cost_rise").get<double>() != 0.0);
  CHECK(cases[4].at("shipped").at("faulted_ticks").get<long long>() > 0);
  CHECK(cases[4].at("control_law").at("faulted_ticks").get<long long>() <
        cases[4].at("shipped").at("faulted_ticks").get<long long>());
  // The unseen dead-zone is identified from its own data.
  const json& rc = j.at("retrain").at("cases");
  REQUIRE(rc.size() == 1);
  for (const char* f : {"b_l", "b_r", "slope_l", "slope_r"}) {
    const double k = rc[0].at("factors").at(f).get<double>();
    CHECK(k >= 0.7);
    CHECK(k <= 1.3);
  }
  CHECK(rc[0].at("breakpoint_error").get<double>() < 0.01);
  const json& dz = rc[0].at("dead_zone").at(0);
  CHECK(dz.at("true_b_r").get<double>() == Approx(0.1 * rc[0]["factors"]["b_r"].get<double>()));
  CHECK(rc[0].at("eta").is_number());
  // A blob without adaptation has no adaptive column.
  CHECK(!j.at("drift").at("adaptive").get<bool>());
  CHECK(!cases[0].contains("adaptive"));
  CHECK(t.files() == std::set<std::string>{"r.json"});
}

TEST_CASE("cli: reruns of collect and sil are byte-identical") {
  const Artifacts& a = artifacts();
  REQUIRE(a.exported.code == 0);
  TempDir t("rerun");
  const std::string cfg = q(a / "small.toml"), params = q(a / "params.bin");
  REQUIRE(adp(t, "collect --config " + cfg + " --out log.csv").code == 0);
  CHECK(read_text(t / "log.csv") == read_text(a / "log.csv"));
  // A different seed gives a different log (the seed is used).
  REQUIRE(adp(t, "collect --config " + cfg + " --out log7.csv --seed 7").code == 0);
  CHECK(read_text(t / "log7.csv") != read_text(a / "log.csv"));

  REQUIRE(adp(t, "sil --config " + cfg + " --params " + params + " --csv t1.csv --json s1.json").code == 0);
  REQUIRE(adp(t, "sil --config " + cfg + " --params " + params + " --csv t2.csv --json s2.json").code == 0);
  CHECK(read_text(t / "t1.csv") == read_text(t / "t2.csv"));
  CHECK(read_text(t / "s1.json") == read_text(t / "s2.json"));
}
