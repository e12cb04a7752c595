// labels: unit
// The data-log reader as real files come: columns by name in any order,
// extra columns ignored, a byte-order mark, CRLF, comments and quotes, rows
// with a missing or non-finite field skipped and counted (and the log
// refused above the limit), runs cut by an episode or t column, per-tick
// rows turned into transitions within a run, and the writer's files read
// back exactly.
#include <catch2/catch.hpp>

#include <unistd.h>

#include <algorithm>

#include <atomic>
#include <filesystem>
#include <string>
#include <vector>

#include "datalog.hpp"
#include "support/files.hpp"

namespace fs = std::filesystem;
using adp::cli::DataLog;
using adp::cli::read_datalog;
using adp::cli::ReadingBounds;
using Catch::Matchers::Contains;

namespace {

// A file in a fresh temporary folder, removed with it.
class TempFile {
 public:
  explicit TempFile(const std::string& text) {
    static std::atomic<int> counter{0};
    dir_ = fs::temp_directory_path() / ("adp-datalog-" + std::to_string(::getpid()) + "-" + std::to_string(counter++));
    fs::create_directories(dir_);
    test_support::write_text(dir_ / "log.csv", text);
  }
  ~TempFile() {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  std::string path() const { return (dir_ / "log.csv").string(); }
  fs::path dir() const { return dir_; }

 private:
  fs::path dir_;
};

DataLog read(const std::string& text, int min_rows = 1, double max_bad = 0.05) {
  const TempFile f(text);
  return read_datalog(f.path(), 2, 1, min_rows, max_bad);
}

std::string refusal(const std::string& text, int min_rows = 1) {
  const TempFile f(text);
  try {
    read_datalog(f.path(), 2, 1, min_rows);
  } catch (const std::exception& e) {
    return e.what();
  }
  FAIL("the log was read");
  return "";
}

}  // namespace

TEST_CASE("datalog: columns are found by name, in any order, and extra columns are ignored") {
  const DataLog log = read(
      "status,x2_next,u1,x2,time_ms,x1,v1,x1_next\n"
      "OK,0.6,0.3,0.5,17,1.0,0.4,1.1\n"
      "OK,0.7,-0.2,0.6,18,1.1,-0.3,1.2\n");
  REQUIRE(log.size() == 2);
  CHECK(log.X(0, 0) == 1.0);
  CHECK(log.X(1, 0) == 0.5);
  CHECK(log.V(0, 0) == 0.4);
  CHECK(log.U(0, 0) == 0.3);
  CHECK(log.Xnext(0, 0) == 1.1);
  CHECK(log.Xnext(1, 0) == 0.6);
  CHECK(log.U(0, 1) == -0.2);
  CHECK(log.info.layout == "transitions");
  CHECK(log.info.ignored_columns == std::vector<std::string>{"status", "time_ms"});
  // The second row starts from the first's x_next: one run, chained.
  CHECK(log.run == std::vector<Eigen::Index>{0, 0});
  CHECK(log.chained[0] == 1);
  CHECK(log.info.runs == 1);
}

TEST_CASE("datalog: a byte-order mark, CRLF, comments, blank lines, quotes and ';' separators are read") {
  const DataLog a = read(
      "\xEF\xBB\xBF# adp collect --config example1.toml\r\n"
      "\r\n"
      "x1,x2,v1,u1,x1_next,x2_next\r\n"
      "# a comment between rows\r\n"
      "\"1.5\", 2 ,0.25,\"0.125\",1.5,2.25\r\n"
      "\r\n");
  REQUIRE(a.size() == 1);
  CHECK(a.X(0, 0) == 1.5);
  CHECK(a.X(1, 0) == 2.0);
  CHECK(a.U(0, 0) == 0.125);
  CHECK(a.Xnext(1, 0) == 2.25);
  CHECK(a.info.rows == 1);
  const DataLog b = read("x1;x2;v1;u1;x1_next;x2_next\n1.5;2;0.25;0.125;1.5;2.25\n");
  CHECK(b.X(0, 0) == 1.5);
  CHECK(b.Xnext(1, 0) == 2.25);
  // With ';' as the separator a decimal comma is not a number: the row is bad.
  CHECK_THAT(refusal("x1;x2;v1;u1;x1_next;x2_next\n1,5;2;0.25;0.125;1.5;2.25\n"),
             Contains("1 of 1 data rows (100.0%)"));
  const DataLog c = read("x1\tx2\tv1\tu1\n0\t0\t1\t0.9\n0.1\t0\t1\t0.9\n");
  CHECK(c.info.layout == "per_tick");
  CHECK(c.size() == 1);
  // Lines that end in a CR alone, as old spreadsheets export them: the same
  // rows and line numbers as with LF.
  std::string lf = "# a comment\nx1,x2,v1,u1,x1_next,x2_next\n";
  for (int k = 0; k < 40; ++k) lf += k == 1 ? "1,2,0.5,oops,1,2\n" : std::to_string(k) + ",2,0.5,0.4,1,2\n";
  std::string cr = lf;
  std::replace(cr.begin(), cr.end(), '\n', '\r');
  const DataLog from_lf = read(lf), from_cr = read(cr);
  REQUIRE(from_cr.size() == 39);
  CHECK(from_cr.X == from_lf.X);
  CHECK(from_cr.line == from_lf.line);
  REQUIRE(from_cr.info.skipped_examples.size() == 1);
  CHECK_THAT(from_cr.info.skipped_examples[0], Contains("line 4: field 4 ('u1') is 'oops'"));
}

TEST_CASE("datalog: rows with a missing or non-finite field are skipped, counted and break the run") {
  std::string text = "x1,x2,v1,u1,episode\n";
  for (int k = 0; k < 40; ++k) {
    std::string x1 = std::to_string(0.01 * k);
    if (k == 10) x1 = "nan";
    if (k == 20) x1 = "";
    text += x1 + ",0," + std::to_string(0.1 * k) + ",0.5,a\n";
  }
  const DataLog log = read(text);
  CHECK(log.info.rows == 40);
  CHECK(log.info.skipped == 2);
  REQUIRE(log.info.skipped_examples.size() == 2);
  CHECK_THAT(log.info.skipped_examples[0], Contains("line 12: field 1 ('x1') is 'nan', not a finite number"));
  CHECK_THAT(log.info.skipped_examples[1], Contains("line 22: field 1 ('x1') is missing"));
  // Per-tick rows: 38 good rows in three runs (0-9, 11-19, 21-39) give 9 + 8 + 18 transitions;
  // none across a skipped row.
  CHECK(log.info.layout == "per_tick");
  CHECK(log.size() == 35);
  CHECK(log.info.runs == 3);
  for (Eigen::Index k = 0; k < log.size(); ++k) CHECK(log.Xnext(0, k) - log.X(0, k) == Approx(0.01));
  // A short row counts as bad too; above 5% of the rows the log is refused.
  std::string many = "x1,x2,v1,u1,x1_next,x2_next\n";
  for (int k = 0; k < 20; ++k) many += k % 10 == 3 ? "1,2,3\n" : "0,0,0,0,0,0\n";
  CHECK_THAT(refusal(many), Contains("2 of 20 data rows (10.0%) have a missing or non-finite field, at most 5% may"));
  CHECK_THAT(refusal(many), Contains("line 5: 3 fields, the header has 6"));
  CHECK(read(many, 1, 0.2).size() == 18);
}

TEST_CASE("datalog: a reading outside the bounds given is a bad row, skipped and counted") {
  std::string text = "x1,x2,v1,u1,x1_next,x2_next\n";
  for (int k = 0; k < 40; ++k) {
    const std::string x = std::to_string(0.01 * k);
    if (k == 5) text += "1e30,0,1,0.9," + x + ",0\n";        // a glitch of the sensor
    else if (k == 7) text += x + ",0,1,0.9,0,-4.0000001\n";  // just outside, in x_next
    else text += x + ",0,1,0.9," + x + ",0\n";
  }
  const TempFile f(text);
  const ReadingBounds fault{Eigen::Vector2d(-4, -4), Eigen::Vector2d(4, 4), "the fault envelope"};
  const DataLog log = read_datalog(f.path(), 2, 1, 1, 0.05, fault);
  CHECK(log.info.skipped == 2);
  CHECK(log.size() == 38);
  REQUIRE(log.info.skipped_examples.size() == 2);
  CHECK_THAT(log.info.skipped_examples[0],
             Contains("line 7: field 1 ('x1') is 1e+30, outside the fault envelope [-4, 4]"));
  CHECK_THAT(log.info.skipped_examples[1],
             Contains("line 9: field 6 ('x2_next') is -4.0000001, outside the fault envelope [-4, 4]"));
  CHECK((log.X.array().abs() <= 4).all());
  // Without bounds every finite reading is data.
  CHECK(read_datalog(f.path(), 2, 1, 1).size() == 40);
  // Above 5% of the rows the log is refused, saying why.
  std::string bad = "x1,x2,v1,u1,x1_next,x2_next\n";
  for (int k = 0; k < 20; ++k) bad += k % 10 == 3 ? "9,0,0,0,0,0\n" : "0,0,0,0,0,0\n";
  const TempFile g(bad);
  try {
    read_datalog(g.path(), 2, 1, 1, 0.05, fault);
    FAIL("the log was read");
  } catch (const std::runtime_error& e) {
    CHECK_THAT(e.what(), Contains("2 of 20 data rows (10.0%) have a missing or non-finite field or a reading "
                                  "outside the fault envelope, at most 5% may"));
  }
}

TEST_CASE("datalog: logs joined end to end: the same header starts a new run, another one is refused") {
  std::string one = "x1,x2,v1,u1,x1_next,x2_next\n";
  for (int k = 0; k < 20; ++k) one += std::to_string(k) + ",0,1,0.9,0,0\n";
  const DataLog same = read(one + one);
  CHECK(same.size() == 40);
  CHECK(same.info.rows == 40);
  CHECK(same.info.skipped == 0);
  CHECK(same.info.runs >= 2);
  CHECK_THAT(refusal(one + "x2,x1,v1,u1,x2_next,x1_next\n0,0,1,0.9,0,0\n"),
             Contains(":22: a header with other columns than line 1's (logs joined end to end?)"));
  // A share just above the limit is not shown as the limit itself.
  std::string over = "x1,x2,v1,u1,x1_next,x2_next\n";
  for (int k = 0; k < 4000; ++k) over += k < 201 ? "nan,0,1,0.9,0,0\n" : "0,0,1,0.9,0,0\n";
  CHECK_THAT(refusal(over), Contains("201 of 4000 data rows (5.025%)"));
  // Numbers that underflow are finite, read as the nearest double; a decimal
  // comma under ';' gets a hint.
  const DataLog tiny = read("x1,x2,v1,u1,x1_next,x2_next\n1e-320,-1e-310,1,0.9,0,0\n");
  CHECK(tiny.X(0, 0) > 0);
  CHECK(tiny.X(1, 0) < 0);
  std::string commas = "x1;x2;v1;u1;x1_next;x2_next\n";
  for (int k = 0; k < 40; ++k) commas += k == 3 ? "0,5;0;1;0.9;0;0\n" : "0.5;0;1;0.9;0;0\n";
  const DataLog c = read(commas);
  REQUIRE(c.info.skipped_examples.size() == 1);
  CHECK_THAT(c.info.skipped_examples[0], Contains("'0,5', not a finite number (a decimal comma?"));
}

TEST_CASE("datalog: a command outside the command bounds given is a bad row, skipped and counted") {
  std::string text = "x1,x2,v1,u1,x1_next,x2_next\n";
  for (int k = 0; k < 40; ++k) text += k == 5 ? "0,0,1e30,0.9,0,0\n" : "0,0,1,0.9,0,0\n";
  const TempFile f(text);
  ReadingBounds b;
  b.command_min = Eigen::VectorXd::Constant(1, -6.3);
  b.command_max = Eigen::VectorXd::Constant(1, 6.3);
  b.command_name = "the command limits widened by their span";
  const DataLog log = read_datalog(f.path(), 2, 1, 1, 0.05, b);
  CHECK(log.size() == 39);
  REQUIRE(log.info.skipped_examples.size() == 1);
  CHECK_THAT(log.info.skipped_examples[0],
             Contains("line 7: field 3 ('v1') is 1e+30, outside the command limits widened by their span [-6.3, 6.3]"));
  CHECK((log.V.array().abs() <= 6.3).all());
  std::string many = "x1,x2,v1,u1,x1_next,x2_next\n";
  for (int k = 0; k < 20; ++k) many += k % 10 == 3 ? "0,0,7,0,0,0\n" : "0,0,0,0,0,0\n";
  const TempFile g(many);
  CHECK_THROWS_WITH(read_datalog(g.path(), 2, 1, 1, 0.05, b),
                    Contains("2 of 20 data rows (10.0%) have a missing or non-finite field or a command outside the "
                             "command limits widened by their span, at most 5% may"));
}

TEST_CASE("datalog: a field with a NUL byte inside is bad, and its example shows the byte") {
  std::string text = "x1,x2,v1,u1,x1_next,x2_next\n";
  for (int k = 0; k < 40; ++k) text += k == 7 ? std::string("0.5\0junk,0,0,0,0,0\n", 19) : "0,0,0,0,0,0\n";
  const DataLog log = read(text);
  CHECK(log.info.skipped == 1);
  CHECK(log.size() == 39);
  REQUIRE(log.info.skipped_examples.size() == 1);
  CHECK_THAT(log.info.skipped_examples[0], Contains("line 9: field 1 ('x1') is '0.5\\x00junk', not a finite number"));
  // In an episode id, a NUL is a damaged row too, not a new episode.
  std::string runs = "x1,x2,v1,u1,episode\n";
  for (int k = 0; k < 40; ++k)
    runs += std::to_string(0.01 * k) + ",0,1,0.9," + (k == 7 ? std::string("run\0a", 5) : std::string("run a")) + "\n";
  const DataLog per_tick = read(runs);
  CHECK(per_tick.info.skipped == 1);
  REQUIRE(per_tick.info.skipped_examples.size() == 1);
  CHECK_THAT(per_tick.info.skipped_examples[0],
             Contains("line 9: field 5 ('episode') is 'run\\x00a', which holds a control character"));
}

TEST_CASE("datalog: an episode or t column cuts the log into runs; no transition crosses a break") {
  SECTION("transition rows, episodes") {
    const DataLog log = read(
        "episode,x1,x2,v1,u1,x1_next,x2_next\n"
        "7,0,0,1,0.9,0.1,0\n"
        "7,0.1,0,1,0.9,0.2,0\n"
        "7,0.5,0,1,0.9,0.6,0\n"  // same episode, not the previous x_next: same run, not chained
        "8,0.6,0,1,0.9,0.7,0\n");
    CHECK(log.run == std::vector<Eigen::Index>{0, 0, 0, 1});
    CHECK(log.chained == std::vector<char>{1, 0, 0, 0});
    CHECK(log.info.run_columns == "episode");
    CHECK(log.info.chained == 1);
  }
  SECTION("transition rows without a run column: chained rows form runs") {
    const DataLog log = read(
        "x1,x2,v1,u1,x1_next,x2_next\n"
        "0,0,1,0.9,0.1,0\n"
        "0.1,0,1,0.9,0.2,0\n"
        "1,1,1,0.9,1.1,1\n");
    CHECK(log.run == std::vector<Eigen::Index>{0, 0, 1});
  }
  SECTION("per-tick rows, t with a gap and a step back") {
    const DataLog log = read(
        "t,x1,x2,v1,u1\n"
        "0.00,0.0,0,1,0.9\n"
        "0.01,0.1,0,1,0.9\n"
        "0.02,0.2,0,1,0.9\n"
        "0.05,0.3,0,1,0.9\n"  // a gap of three ticks: a new run
        "0.06,0.4,0,1,0.9\n"
        "0.01,0.5,0,1,0.9\n"  // t falls: a new run
        "0.02,0.6,0,1,0.9\n");
    CHECK(log.info.layout == "per_tick");
    CHECK(log.info.run_columns == "t");
    REQUIRE(log.size() == 4);
    CHECK(log.run == std::vector<Eigen::Index>{0, 0, 1, 2});
    CHECK(log.X(0, 2) == 0.3);
    CHECK(log.Xnext(0, 2) == 0.4);
    CHECK(log.Xnext(0, 3) == 0.6);
    CHECK(log.chained == std::vector<char>{1, 0, 0, 0});
  }
  SECTION("per-tick rows, episode ids as text") {
    const DataLog log = read(
        "x1,x2,v1,u1,episode\n"
        "0,0,1,0.9,run a\n"
        "0.1,0,1,0.9,run a\n"
        "0.2,0,1,0.9,run b\n"
        "0.3,0,1,0.9,run b\n");
    CHECK(log.size() == 2);
    CHECK(log.run == std::vector<Eigen::Index>{0, 1});
  }
}

TEST_CASE("datalog: a t that never rises is counted, and a per-tick log of it says why it has no transitions") {
  std::string constant = "t,x1,x2,v1,u1\n", countdown = constant, transitions = "t,x1,x2,v1,u1,x1_next,x2_next\n";
  for (int k = 0; k < 6; ++k) {
    const std::string x = std::to_string(0.1 * k) + ",0,1,0.9";
    constant += "5," + x + "\n";
    countdown += std::to_string(10 - k) + "," + x + "\n";
    transitions += "5," + x + "," + std::to_string(0.1 * k + 0.1) + ",0\n";
  }
  for (const std::string& text : {constant, countdown})
    CHECK_THAT(refusal(text), Contains("0 transitions (per-tick rows, consecutive within a run)") &&
                                  Contains("t does not rise from one row to the next in 5 of 5 pairs of rows"));
  const DataLog log = read(transitions);
  CHECK(log.size() == 6);
  CHECK(log.info.t_pairs == 5);
  CHECK(log.info.t_not_rising == 5);
  CHECK(log.run == std::vector<Eigen::Index>{0, 1, 2, 3, 4, 5});
  // A rising t: none, and a log too short says nothing of t.
  CHECK(read("t,x1,x2,v1,u1\n0,0,0,1,0.9\n1,0.1,0,1,0.9\n").info.t_not_rising == 0);
  CHECK_THAT(refusal("t,x1,x2,v1,u1\n0,0,0,1,0.9\n1,0.1,0,1,0.9\n", 5), !Contains("t does not rise"));
}

TEST_CASE("datalog: headers that do not fit the config are refused, naming what the log has") {
  CHECK_THAT(refusal("x1,x2,x3,v1,u1,x1_next,x2_next,x3_next\n0,0,0,0,0,0,0,0\n"),
             Contains(":1: the data log has n=3 m=1 (columns x1,x2,x3; v1; u1), the config's plant n=2 m=1"));
  CHECK_THAT(refusal("x1,x2,v1,u1,v2,u2\n0,0,0,0,0,0\n0,0,0,0,0,0\n"), Contains("the data log has n=2 m=2"));
  // A state column skipped in the numbering is named; upper-case names get a hint.
  CHECK_THAT(refusal("x1,x3,v1,u1\n0,0,0,0\n"),
             Contains("the data log has n=3 m=1 (columns x1,x3 without x2; v1; u1), the config's plant n=2 m=1"));
  CHECK_THAT(refusal("X1,X2,v1,u1\n0,0,0,0\n"), Contains("n=0 m=1 (columns no x column; v1; u1)") &&
                                                    Contains("(column names are case-sensitive: 'X1' would be 'x1')"));
  // A thousand state columns are listed cut short.
  std::string wide;
  for (int i = 1; i <= 1000; ++i) wide += "x" + std::to_string(i) + ",";
  const std::string many = refusal(wide + "v1,u1\n0\n");
  CHECK_THAT(many, Contains("x1,x2,x3,x4,x5,x6,x7,x8,... (1000 in all)"));
  CHECK(many.size() < 1000);
  CHECK_THAT(refusal("x1,x2,v1,x1_next,x2_next\n0,0,0,0,0\n"), Contains(":1: no column 'u1'"));
  CHECK_THAT(refusal("x1,x2,v1,u1,x1_next\n0,0,0,0,0\n"), Contains(":1: no column 'x2_next'"));
  // A header of a megabyte (one long junk column) is shown cut short, its
  // control characters escaped.
  const std::string junk = refusal("x1,x2,v1,x1_next,x2_next,\x1b" + std::string(1 << 20, 'j') + "\n0,0,0,0,0,0\n");
  CHECK_THAT(junk, Contains("no column 'u1'"));
  CHECK(junk.size() < 1000);
  CHECK(junk.find('\x1b') == std::string::npos);
  CHECK_THAT(refusal("x1,x2,v1,u1,u1\n0,0,0,0,0\n"), Contains("column 'u1' is named twice (columns 4 and 5)"));
  CHECK_THAT(refusal("# only a comment\n\n"), Contains("empty data log"));
  CHECK_THAT(refusal("x1,x2,v1,u1,x1_next,x2_next\n0,0,0,0,0,0\n", 2), Contains("1 transitions, at least 2 needed"));
  CHECK_THAT(refusal("x1,x2,v1,u1\n0,0,0,0\n"), Contains("0 transitions (per-tick rows, consecutive within a run)"));
}

TEST_CASE("datalog: what the writer writes is read back exactly, in both layouts") {
  DataLog log;
  log.n = 2;
  log.m = 1;
  log.X.resize(2, 5);
  log.V.resize(1, 5);
  log.U.resize(1, 5);
  log.Xnext.resize(2, 5);
  for (int k = 0; k < 5; ++k) {
    log.X.col(k) << 0.1 * k + 1.0 / 3.0, -0.2 * k;
    log.Xnext.col(k) << 0.1 * (k + 1) + 1.0 / 3.0, -0.2 * (k + 1);
    log.V(0, k) = 0.7 - 0.3 * k;
    log.U(0, k) = k == 2 ? 0.0 : 0.6 - 0.3 * k;
  }
  log.run = {0, 0, 0, 1, 1};
  const TempFile f("");
  const std::string path = (f.dir() / "written.csv").string();
  test_support::write_text(path, adp::cli::datalog_csv(log, "# adp collect: a provenance line\n"));
  const DataLog a = read_datalog(path, 2, 1, 1);
  CHECK(a.X == log.X);
  CHECK(a.V == log.V);
  CHECK(a.U == log.U);
  CHECK(a.Xnext == log.Xnext);
  CHECK(a.run == log.run);
  // Within a run each row starts from the last one's x_next (the same expression, the same double).
  CHECK(a.chained == std::vector<char>{1, 1, 0, 1, 0});
  test_support::write_text(path, adp::cli::datalog_csv(log, "# adp collect: a provenance line\n", true));
  const DataLog b = read_datalog(path, 2, 1, 1);
  // Per-tick rows: each run loses its last transition, whose next state no row holds.
  REQUIRE(b.size() == 3);
  CHECK(b.X.col(0) == log.X.col(0));
  CHECK(b.Xnext.col(0) == log.X.col(1));
  CHECK(b.run == std::vector<Eigen::Index>{0, 0, 1});
  CHECK(b.chained == std::vector<char>{1, 0, 0});
}
