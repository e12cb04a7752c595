// labels: per-case
// Every verb is all-or-nothing over its outputs (adp::files::Transaction):
// outputs staged under unique names beside their targets, renamed only when
// all are written, earlier renames undone when a later one fails, nothing
// left by a failure or by SIGINT/SIGTERM, and what a SIGKILL leaves is
// recognised and put right by the next write into the same place.
#include <catch2/catch.hpp>

#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <csignal>
#include <filesystem>
#include <regex>
#include <set>
#include <string>
#include <vector>

#include "adp/files/files.hpp"
#include "support/adp_process.hpp"

namespace fs = std::filesystem;
using Catch::Matchers::Contains;
using Catch::Matchers::StartsWith;
using namespace test_support;

namespace {

std::set<std::string> names(const fs::path& dir) {
  std::set<std::string> out;
  for (const auto& e : fs::directory_iterator(dir)) out.insert(e.path().filename().string());
  return out;
}

// Entries of dir that a transaction or lock leaves while it runs.
std::vector<std::string> leftovers(const fs::path& dir) {
  std::vector<std::string> out;
  for (const std::string& n : names(dir))
    if (n.find(".adp-") != std::string::npos) out.push_back(n);
  return out;
}

// A process id that no longer runs: a child that has exited and been reaped.
long dead_pid() {
  const pid_t pid = ::fork();
  if (pid == 0) ::_exit(0);
  int st = 0;
  ::waitpid(pid, &st, 0);
  return pid;
}

void check_one_error_line(const Result& r) {
  INFO("stderr: " << r.err);
  CHECK(line_count(r.err) == 1);
  CHECK_THAT(r.err, StartsWith("adp: error:"));
}

}  // namespace

TEST_CASE("a staged file appears only at commit and whole", "[unit]") {
  Sandbox s("stage");
  const fs::path t = s / "out.csv";
  adp::files::Transaction tx;
  tx.write(t, "a,b\n1,2\n");
  CHECK(!fs::exists(t));
  REQUIRE(leftovers(s.dir()).size() == 1);
  tx.commit();
  CHECK(read_text(t) == "a,b\n1,2\n");
  CHECK(leftovers(s.dir()).empty());
}

TEST_CASE("without a commit nothing is left behind", "[unit]") {
  Sandbox s("nocommit");
  write_text(s / "keep.json", "{}");
  {
    adp::files::Transaction tx;
    tx.write(s / "a.json", "{\"a\": 1}");
    tx.write(s / "keep.json", "{\"replaced\": true}");
    tx.stage_folder(s / "folder");
  }
  CHECK(names(s.dir()) == std::set<std::string>{"keep.json"});
  CHECK(read_text(s / "keep.json") == "{}");
}

TEST_CASE("temporaries have unique names beside the target and never touch X.tmp", "[unit]") {
  Sandbox s("names");
  write_text(s / "out.csv.tmp", "the user's own file");
  adp::files::Transaction a, b;
  a.write(s / "out.csv", "first");
  b.write(s / "out.csv", "second");
  const auto left = leftovers(s.dir());
  REQUIRE(left.size() == 2);
  const std::regex pattern("\\.out\\.csv\\.adp-new-" + std::to_string(::getpid()) + "-[0-9a-f]{16}");
  for (const std::string& n : left) CHECK(std::regex_match(n, pattern));
  CHECK(left[0] != left[1]);
  a.commit();
  b.commit();
  CHECK(read_text(s / "out.csv") == "second");
  CHECK(read_text(s / "out.csv.tmp") == "the user's own file");
  CHECK(leftovers(s.dir()).empty());
}

TEST_CASE("a failed rename puts back the outputs already replaced", "[unit]") {
  Sandbox s("restore");
  write_text(s / "params.bin", "old blob");
  adp::files::Transaction tx;
  tx.write(s / "params.bin", "new blob");
  tx.write(s / "params.hpp", "new header");
  // A folder appears where the second output goes: its rename must fail.
  fs::create_directories(s / "params.hpp" / "inside");
  try {
    tx.commit();
    FAIL("the commit should have failed");
  } catch (const std::runtime_error& e) {
    CHECK_THAT(e.what(), Contains("params.hpp"));
    CHECK_THAT(e.what(), Contains("Is a directory"));
    CHECK_THAT(e.what(), Contains("old versions back"));
  }
  CHECK(read_text(s / "params.bin") == "old blob");
  CHECK(fs::is_directory(s / "params.hpp" / "inside"));
  CHECK(leftovers(s.dir()).empty());
}

TEST_CASE("a replaced file keeps its mode", "[unit]") {
  Sandbox s("mode");
  write_text(s / "log.csv", "old");
  fs::permissions(s / "log.csv", fs::perms::owner_read | fs::perms::owner_write);
  adp::files::Transaction tx;
  tx.write(s / "log.csv", "new");
  tx.commit();
  CHECK(read_text(s / "log.csv") == "new");
  CHECK((fs::status(s / "log.csv").permissions() & fs::perms::all) == (fs::perms::owner_read | fs::perms::owner_write));
}

TEST_CASE("a staged folder replaces an earlier one at commit and the old one goes after", "[unit]") {
  Sandbox s("folder");
  fs::create_directories(s / "res");
  write_text(s / "res" / "old.txt", "old");
  adp::files::Transaction tx;
  const fs::path stage = tx.stage_folder(s / "res");
  write_text(stage / "new.txt", "new");
  CHECK(fs::exists(stage / ".adp-staging"));
  CHECK(names(s / "res") == std::set<std::string>{"old.txt"});
  tx.commit();
  CHECK(names(s / "res") == std::set<std::string>{"new.txt"});
  CHECK(leftovers(s.dir()).empty());
}

TEST_CASE("a rollback removes the folders it created above a target", "[unit]") {
  Sandbox s("parents");
  {
    adp::files::Transaction tx;
    tx.make_parent_folders(s / "out" / "deep" / "res");
    CHECK(fs::is_directory(s / "out" / "deep"));
    tx.stage_folder(s / "out" / "deep" / "res");
  }
  CHECK(names(s.dir()).empty());
}

TEST_CASE("what a dead process left is removed by the next write into the same place", "[unit]") {
  Sandbox s("recover");
  const std::string dead = std::to_string(dead_pid());
  write_text(s / (".t.csv.adp-new-" + dead + "-0123456789abcdef"), "half a file");
  write_text(s / (".t.csv.adp-old-" + dead + "-0123456789abcde0"), "an old version");
  write_text(s / "t.csv", "the current version");
  fs::create_directories(s / (".res.adp-new-" + dead + "-0123456789abcdef"));
  write_text(s / (".res.adp-new-" + dead + "-0123456789abcdef") / ".adp-staging", "");
  write_text(s / (".res.adp-new-" + dead + "-0123456789abcdef") / "log.csv", "partial");
  // Not recognisably a staged folder (no marker, and not empty): left alone.
  fs::create_directories(s / (".res.adp-new-" + dead + "-00000000000000aa"));
  write_text(s / (".res.adp-new-" + dead + "-00000000000000aa") / "mine.txt", "a file adp did not make");
  adp::files::Transaction tx;
  tx.write(s / "t.csv", "new");
  tx.stage_folder(s / "res");
  tx.commit();
  CHECK(read_text(s / "t.csv") == "new");
  std::set<std::string> want{"t.csv", "res", ".res.adp-new-" + dead + "-00000000000000aa"};
  CHECK(names(s.dir()) == want);
  CHECK(read_text(s / (".res.adp-new-" + dead + "-00000000000000aa") / "mine.txt") == "a file adp did not make");
}

TEST_CASE("what a running process is writing is left alone", "[unit]") {
  Sandbox s("alive");
  const std::string parent = std::to_string(::getppid());
  const std::string name = ".t.csv.adp-new-" + parent + "-0123456789abcdef";
  write_text(s / name, "being written");
  CHECK(adp::files::recover(s / "t.csv") == 0);
  CHECK(fs::exists(s / name));
}

TEST_CASE("an old version a dead process left comes back where the target is missing", "[unit]") {
  Sandbox s("restoreold");
  const std::string dead = std::to_string(dead_pid());
  write_text(s / (".params.bin.adp-old-" + dead + "-0123456789abcdef"), "the blob before");
  CHECK(adp::files::recover(s / "params.bin") == 1);
  CHECK(read_text(s / "params.bin") == "the blob before");
  CHECK(leftovers(s.dir()).empty());
}

TEST_CASE("a staged folder killed before its marker is removed only while empty", "[unit]") {
  Sandbox s("nomarker");
  const std::string dead = std::to_string(dead_pid());
  const std::string empty = ".res.adp-new-" + dead + "-0123456789abcdef";
  const std::string full = ".res.adp-new-" + dead + "-fedcba9876543210";
  fs::create_directory(s / empty);  // made, then killed before its .adp-staging marker
  fs::create_directory(s / full);
  write_text(s / full / "notes.txt", "not recognisably adp's");
  CHECK(adp::files::recover(s / "res") == 1);
  CHECK_FALSE(fs::exists(s / empty));
  CHECK(read_text(s / full / "notes.txt") == "not recognisably adp's");
}

TEST_CASE("a target lock refuses a second holder and is taken over from a dead one", "[unit]") {
  Sandbox s("lock");
  int ready[2];
  REQUIRE(::pipe(ready) == 0);
  const pid_t child = ::fork();
  if (child == 0) {
    adp::files::TargetLock lock(s / "res");
    const char c = 'x';
    if (::write(ready[1], &c, 1) != 1) ::_exit(1);
    ::pause();
    ::_exit(0);
  }
  char c = 0;
  REQUIRE(::read(ready[0], &c, 1) == 1);
  try {
    adp::files::TargetLock second(s / "res");
    FAIL("a second lock was granted");
  } catch (const std::runtime_error& e) {
    CHECK_THAT(e.what(), Contains("pid " + std::to_string(child)));
  }
  ::kill(child, SIGKILL);
  int st = 0;
  ::waitpid(child, &st, 0);
  CHECK(fs::exists(s / ".res.adp-lock"));  // what SIGKILL leaves
  { adp::files::TargetLock taken(s / "res"); }
  CHECK(!fs::exists(s / ".res.adp-lock"));
  ::close(ready[0]);
  ::close(ready[1]);
}

TEST_CASE("export with an unwritable header path replaces nothing", "[sil][needs:chain]") {
  Sandbox s("export");
  for (const char* f : {"small.toml", "identified.json", "trained.json", "params.bin"})
    fs::copy_file(chain() / f, s / f);
  write_text(s / "notafolder", "a file");
  const std::string blob = read_text(s / "params.bin");
  const auto before = snapshot(s.dir());
  const Result r = run_adp(s, {"export", "--config", "small.toml", "--identified", "identified.json", "--trained",
                               "trained.json", "--out", "params.bin", "--header", "notafolder/params.hpp"});
  CHECK(r.code != 0);
  check_one_error_line(r);
  CHECK_THAT(r.err, Contains("notafolder"));
  CHECK(differences(before, snapshot(s.dir())).empty());
  CHECK(read_text(s / "params.bin") == blob);
}

TEST_CASE("sil with an unwritable json path writes no csv", "[sil][needs:chain]") {
  Sandbox s("sil");
  const Result r = run_adp(s, {"sil", "--config", (chain() / "small.toml").string(), "--params",
                               (chain() / "params.bin").string(), "--csv", "t.csv", "--json", "missing/s.json"});
  CHECK(r.code != 0);
  check_one_error_line(r);
  CHECK_THAT(r.err, Contains("missing"));
  CHECK_THAT(r.err, Contains("does not exist"));
  CHECK(names(s.dir()).empty());
}

TEST_CASE("the outputs of a verb are replaced together", "[sil][needs:chain]") {
  Sandbox s("together");
  for (const char* f : {"small.toml", "identified.json", "trained.json", "params.bin", "params_example1.hpp"})
    fs::copy_file(chain() / f, s / f);
  write_text(s / "params.bin", read_text(s / "params.bin").substr(0, 100));  // an adp blob, damaged: still adp's
  const Result r = run_adp(s, {"export", "--config", "small.toml", "--identified", "identified.json", "--trained",
                               "trained.json", "--out", "params.bin"});
  INFO("stderr: " << r.err);
  REQUIRE(r.code == 0);
  CHECK(read_text(s / "params.bin") == read_text(chain() / "params.bin"));
  CHECK(read_text(s / "params_example1.hpp") == read_text(chain() / "params_example1.hpp"));
  CHECK(leftovers(s.dir()).empty());
}

TEST_CASE("SIGTERM during adp run removes its staging folder and its lock", "[sil]") {
  Sandbox s("sigterm");
  write_text(s / "small.toml", small_config_text());
  const auto before = snapshot(s.dir());
  Process p({"run", "--config", "small.toml", "--out", "res"}, s.dir(), s.capture());
  const bool staged = eventually([&] { return leftovers(s.dir()).size() == 2; }, 20.0);  // staging folder and lock
  REQUIRE(staged);
  p.signal(SIGTERM);
  const Result r = p.wait();
  CHECK(r.signal == SIGTERM);
  check_one_error_line(r);
  CHECK_THAT(r.err, Contains("stopped by signal 15"));
  CHECK(differences(before, snapshot(s.dir())).empty());
}

TEST_CASE("SIGINT during the figures stops the figure script and removes everything", "[sil][slow]") {
  Sandbox s("sigint");
  write_text(s / "small.toml", small_config_text());
  // A figure script that records its pid and waits, standing in for plot.py.
  const fs::path stub = s.capture() / "slow-python";
  write_text(stub,
             "#!/usr/bin/python3\nimport os, sys, time\n"
             "open(sys.argv[2] + '/started', 'w').write(str(os.getpid()))\ntime.sleep(60)\n");
  fs::permissions(stub, fs::perms::owner_all);
  const auto before = snapshot(s.dir());
  Process p({"run", "--config", "small.toml", "--out", "res"}, s.dir(), s.capture(), {{"ADP_PYTHON", stub.string()}});
  fs::path started;
  const bool in_figures = eventually(
      [&] {
        std::error_code ec;
        for (fs::directory_iterator it(s.dir(), ec), end; !ec && it != end; it.increment(ec))
          if (fs::exists(it->path() / "started", ec)) started = it->path() / "started";
        try {
          return !started.empty() && !read_text(started).empty();
        } catch (const std::exception&) {
          return false;
        }
      },
      60.0);
  REQUIRE(in_figures);
  const long child = std::stol(read_text(started));
  p.signal(SIGINT);
  const Result r = p.wait();
  CHECK(r.signal == SIGINT);
  check_one_error_line(r);
  CHECK(eventually([&] { return ::kill(static_cast<pid_t>(child), 0) != 0; }, 5.0));
  CHECK(differences(before, snapshot(s.dir())).empty());
}

TEST_CASE("SIGKILL leaves recognisable files that the next run into the same place removes", "[sil][slow]") {
  Sandbox s("sigkill");
  write_text(s / "small.toml", small_config_text());
  {
    Process p({"run", "--config", "small.toml", "--out", "res"}, s.dir(), s.capture());
    REQUIRE(eventually([&] { return leftovers(s.dir()).size() == 2; }, 20.0));
    p.signal(SIGKILL);
    CHECK(p.wait().signal == SIGKILL);
  }
  const auto left = leftovers(s.dir());
  REQUIRE(left.size() == 2);
  const std::regex staged("\\.res\\.adp-new-[0-9]+-[0-9a-f]{16}");
  CHECK((std::regex_match(left[0], staged) || std::regex_match(left[1], staged)));
  CHECK(std::count(left.begin(), left.end(), ".res.adp-lock") == 1);
  const Result r = run_adp(s, {"run", "--config", "small.toml", "--out", "res"}, {{"ADP_PYTHON", "/bin/true"}});
  INFO("stderr: " << r.err);
  REQUIRE(r.code == 0);
  CHECK(leftovers(s.dir()).empty());
  CHECK(fs::exists(s / "res" / "params.bin"));
}
