// labels: per-case
// No shell anywhere: the figure script starts through posix_spawn with an
// argument vector (tools/cli/process.cpp), so a path or a name reaches it
// byte for byte, whatever it holds; the child starts with no signal blocked
// and none of adp's files open; and an adp run with shell metacharacters in
// every path it is given changes nothing outside its output folder.
#include <catch2/catch.hpp>

#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <regex>
#include <string>
#include <vector>

#include "adp/files/files.hpp"
#include "process.hpp"
#include "support/adp_process.hpp"

namespace fs = std::filesystem;
using Catch::Matchers::Contains;
using Catch::Matchers::StartsWith;
using namespace test_support;

namespace {

// Runs python3 printing its first argument's bytes; returns what it printed.
std::string echo_through_child(const Sandbox& s, const std::string& arg) {
  const fs::path log = s / "child.log";
  fs::remove(log);
  const adp::cli::ChildExit e = adp::cli::run_program(
      {"python3", "-S", "-c", "import os, sys; sys.stdout.buffer.write(os.fsencode(sys.argv[1]))", arg}, log);
  REQUIRE(e.ok());
  return read_text(log);
}

// The argument reaches the child unchanged and no shell ran the commands in it.
void check_verbatim(const std::string& tag, const std::string& text) {
  Sandbox s(tag);
  const std::string canary = (s / "PWNED").string();
  const std::string arg = text + " $(touch " + canary + ") `touch " + canary + "`; touch " + canary;
  CHECK(echo_through_child(s, arg) == arg);
  CHECK(!fs::exists(canary));
}

const std::string kMeta = "sp ace 'sq' \"dq\" $HOME ${X} \\back\\slash `tick` ;&|<>*?~# \u00e9\u2713";

}  // namespace

TEST_CASE("a child gets a path with spaces as it is", "[unit]") { check_verbatim("space", "out dir/with  two spaces"); }

TEST_CASE("a child gets single and double quotes as they are", "[unit]") {
  check_verbatim("quotes", "it's a \"quoted\" 'name'");
}

TEST_CASE("a child gets dollar signs and backticks as they are", "[unit]") {
  check_verbatim("dollar", "$HOME $(id) ${PATH} `id` $$");
}

TEST_CASE("a child gets backslashes as they are", "[unit]") { check_verbatim("backslash", "C:\\data\\run\\ \\n \\\\"); }

TEST_CASE("a child gets unicode as it is", "[unit]") {
  check_verbatim("unicode", "r\u00e9sultats/\u5b9f\u9a13/\u0394t \u2713 \U0001F600");
}

TEST_CASE("a child gets shell operators and a newline as they are", "[unit]") {
  check_verbatim("operators", "a;b&c|d>e<f*g?h~i#j\nk");
}

TEST_CASE("the child starts with no signal blocked and none of the files adp holds", "[unit]") {
  Sandbox s("mask");
  adp::files::TargetLock lock(s / "res");  // an open file of adp's
  sigset_t block, old;
  sigemptyset(&block);
  sigaddset(&block, SIGINT);
  sigaddset(&block, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &block, &old);  // as adp's main thread runs
  const fs::path log = s / "child.log";
  const adp::cli::ChildExit e =
      adp::cli::run_program({"python3", "-S", "-c",
                             "import os\n"
                             "print([l.split()[1] for l in open('/proc/self/status') if l.startswith('SigBlk')][0])\n"
                             "for fd in os.listdir('/proc/self/fd'):\n"
                             "    try: print(os.readlink('/proc/self/fd/' + fd))\n"
                             "    except OSError: pass\n"},
                            log);
  pthread_sigmask(SIG_SETMASK, &old, nullptr);
  REQUIRE(e.ok());
  const std::string out = read_text(log);
  CHECK_THAT(out, StartsWith("0000000000000000\n"));
  CHECK_THAT(out, !Contains(".res.adp-lock"));
}

TEST_CASE("a child killed by a signal is reported with the signal", "[unit]") {
  Sandbox s("killed");
  const adp::cli::ChildExit e =
      adp::cli::run_program({"python3", "-S", "-c", "import os; os.kill(os.getpid(), 9)"}, s / "child.log");
  CHECK(e.signal == 9);
  CHECK(e.code == 0);
  CHECK_THAT(e.text(), StartsWith("killed by signal 9"));
}

TEST_CASE("a program that cannot start is one error naming it", "[unit]") {
  Sandbox s("missing");
  CHECK_THROWS_WITH(adp::cli::run_program({(s / "no such program").string()}, s / "child.log"),
                    Contains("cannot start") && Contains("no such program"));
}

TEST_CASE("no host source starts a shell", "[unit]") {
  const std::regex cpp(R"((^|[^_a-zA-Z])(system|popen|execl|execlp)\s*\(|/bin/sh)");
  const std::regex py(R"(shell\s*=\s*True|os\.system|os\.popen|subprocess\.getoutput)");
  std::vector<std::string> found;
  for (const char* dir : {"tools", "sim", "firmware", "hal"})
    for (const auto& e : fs::recursive_directory_iterator(source_dir() / dir)) {
      const std::string ext = e.path().extension().string();
      const bool is_cpp = ext == ".cpp" || ext == ".hpp" || ext == ".h";
      const bool is_py = ext == ".py" || e.path().filename() == "results";
      if (!e.is_regular_file() || (!is_cpp && !is_py)) continue;
      std::ifstream in(e.path());
      std::string line;
      for (int n = 1; std::getline(in, line); ++n)
        if (std::regex_search(line, is_cpp ? cpp : py)) found.push_back(e.path().string() + ":" + std::to_string(n));
    }
  for (const std::string& f : found) FAIL_CHECK("a shell is started at " << f);
  CHECK(found.empty());
}

TEST_CASE("every verb takes paths with shell metacharacters as they are", "[sil][needs:chain]") {
  Sandbox s("verbs");
  const fs::path dir = s / kMeta;
  fs::create_directories(dir);
  fs::copy_file(chain() / "small.toml", dir / "c.toml");
  fs::copy_file(chain() / "params.bin", dir / "p.bin");
  const auto before = snapshot(s.dir());
  const Result c = run_adp(s, {"collect", "--config", (dir / "c.toml").string(), "--out", (dir / "l $x.csv").string(),
                               "--samples", "150"});
  INFO("stderr: " << c.err);
  REQUIRE(c.code == 0);
  const Result v = run_adp(s, {"sil", "--config", (dir / "c.toml").string(), "--params", (dir / "p.bin").string(),
                               "--csv", (dir / "t 'q'.csv").string(), "--json", (dir / "s \"q\".json").string()});
  INFO("stderr: " << v.err);
  REQUIRE(v.code == 0);
  std::vector<std::string> changed = differences(before, snapshot(s.dir()));
  std::sort(changed.begin(), changed.end());
  CHECK(changed == std::vector<std::string>{kMeta + "/l $x.csv", kMeta + "/s \"q\".json", kMeta + "/t 'q'.csv"});
}

TEST_CASE("a config name with shell metacharacters is refused and changes nothing", "[sil]") {
  Sandbox s("name");
  write_text(s / "c.toml", edit(small_config_text(), "name = \"example1\"", "name = \"x'; touch PWNED; '\""));
  const auto before = snapshot(s.dir());
  const Result r = run_adp(s, {"run", "--config", "c.toml"});
  INFO("stderr: " << r.err);
  CHECK(r.code != 0);
  CHECK(line_count(r.err) == 1);
  CHECK_THAT(r.err, Contains("not a plain file name"));
  CHECK(differences(before, snapshot(s.dir())).empty());
}

TEST_CASE("adp run with shell metacharacters in its paths changes nothing outside its output", "[sil][slow]") {
  Sandbox s("metarun");
  // HOME, the working folder and the config's folder all inside the sandbox,
  // so the snapshot sees any file a shell would touch.
  fs::create_directories(s / "home");
  fs::create_directories(s / "cwd");
  const fs::path cfg_dir = s / ("cfg " + kMeta);
  fs::create_directories(cfg_dir);
  write_text(cfg_dir / "c $(touch PWNED).toml", small_config_text());
  const std::string out = "out $(touch PWNED) `touch PWNED` ;touch PWNED; " + kMeta + "/res";
  const auto before = snapshot(s.dir());
  const Result r =
      run_adp({"run", "--config", (cfg_dir / "c $(touch PWNED).toml").string(), "--out", out}, s / "cwd", s.capture(),
              {{"HOME", (s / "home").string()},
               // matplotlib's own font cache, which it keeps under $HOME otherwise
               {"MPLCONFIGDIR", (s.capture() / "mpl").string()}});
  INFO("stderr: " << r.err);
  REQUIRE(r.code == 0);
  const std::string out_top = "cwd/out $(touch PWNED) `touch PWNED` ;touch PWNED; " + kMeta;
  for (const std::string& d : differences(before, snapshot(s.dir())))
    if (d != out_top && d.rfind(out_top + "/res", 0) != 0) FAIL_CHECK("changed outside the output folder: " << d);
  // The figure script got the path: the figures are there.
  const fs::path res = s / out_top / "res";
  for (const char* f : {"value_iterations.png", "states.png", "value_control.png", "dead_zone_io.png",
                        "dead_zone_identified.png", "policy_slice.png", "gap_grid.png", "params.bin", "report.json"})
    CHECK(fs::is_regular_file(res / f));
  CHECK(!fs::exists(fs::temp_directory_path() / "PWNED"));
}
