// labels: per-case
// Host tools never destroy what they did not make. adp run writes a new
// folder or one an earlier adp run made (its manifest lists every file),
// never the working folder, a folder above it, the root, the home folder, a
// folder holding an input, a file or a link; a second run into a folder it
// is writing is refused. A single-file output replaces only a file adp made
// (or any file with --force), and never an input. Every refusal is one line
// on stderr, a non-zero exit, and no file changed.
#include <catch2/catch.hpp>

#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <vector>

#include "adp/files/files.hpp"
#include "outputs.hpp"
#include "support/adp_process.hpp"
#include "support/refusal.hpp"

namespace fs = std::filesystem;
using Catch::Matchers::Contains;
using Catch::Matchers::StartsWith;
using nlohmann::json;
using namespace test_support;

namespace {

void small_config(const Sandbox& s, const std::string& name = "small.toml") {
  write_text(s / name, small_config_text());
}

// A folder as an earlier adp run leaves it: one file and its manifest.
void fake_earlier_result(const fs::path& dir) {
  fs::create_directories(dir);
  const std::string report = "{\"provenance\": {\"made_by\": \"adp run\"}}\n";
  write_text(dir / "report.json", report);
  const json manifest{{"made_by", "adp run"},
                      {"files",
                       {{"report.json",
                         {{"bytes", report.size()}, {"fnv1a64", adp::files::hex64(adp::files::fnv1a64(report))}}}}}};
  write_text(dir / "adp-manifest.json", manifest.dump(2));
}

void copy_chain(const Sandbox& s, const std::vector<std::string>& files) {
  for (const std::string& f : files) fs::copy_file(chain() / f, s / f);
}

}  // namespace

TEST_CASE("the shared chain of artifacts is built", "[sil][setup:chain]") {
  build_chain(fixture_dir("chain"));
  for (const char* f :
       {"small.toml", "log.csv", "identified.json", "trained.json", "params.bin", "params_example1.hpp"})
    CHECK(fs::is_regular_file(fixture_dir("chain") / f));
}

TEST_CASE("a trailing slash and dot segments name the same path", "[unit]") {
  using adp::cli::normal_path;
  const fs::path p = normal_path("res", "--out");
  CHECK(p.is_absolute());
  CHECK(normal_path("res/", "--out") == p);
  CHECK(normal_path("./res", "--out") == p);
  CHECK(normal_path("res//", "--out") == p);
  CHECK(normal_path("x/../res", "--out") == p);
  CHECK_THROWS_WITH(normal_path("", "--out"), Contains("--out: the path is empty"));
}

TEST_CASE("run refuses the working folder", "[sil]") {
  Sandbox s("dot");
  small_config(s);
  CHECK_THAT(refused(s, {"run", "--config", "small.toml", "--out", "."}), Contains("working folder"));
}

TEST_CASE("run refuses the folder above the working folder", "[sil]") {
  Sandbox s("dotdot");
  small_config(s);
  CHECK_THAT(refused(s, {"run", "--config", "small.toml", "--out", ".."}), Contains("working folder"));
}

TEST_CASE("run refuses the root folder", "[sil]") {
  Sandbox s("root");
  small_config(s);
  CHECK_THAT(refused(s, {"run", "--config", "small.toml", "--out", "/"}), Contains("root folder"));
}

TEST_CASE("run refuses the home folder", "[sil]") {
  Sandbox s("home");
  small_config(s);
  fs::create_directories(s / "home" / "me");
  const std::string home = (s / "home" / "me").string();
  CHECK_THAT(refused(s, {"run", "--config", "small.toml", "--out", home}, {{"HOME", home}}), Contains("home folder"));
  CHECK_THAT(refused(s, {"run", "--config", "small.toml", "--out", (s / "home").string()}, {{"HOME", home}}),
             Contains("home folder"));
}

TEST_CASE("run refuses a folder of other files", "[sil]") {
  Sandbox s("foreign");
  small_config(s);
  fs::create_directories(s / "results");
  write_text(s / "results" / "thesis.tex", "months of work");
  CHECK_THAT(refused(s, {"run", "--config", "small.toml", "--out", "results"}), Contains("adp-manifest.json"));
  CHECK_THAT(refused(s, {"run", "--config", "small.toml", "--out", "results/"}), Contains("folder of other files"));
}

TEST_CASE("run refuses a file as its folder", "[sil]") {
  Sandbox s("file");
  small_config(s);
  write_text(s / "notes.txt", "mine");
  CHECK_THAT(refused(s, {"run", "--config", "small.toml", "--out", "notes.txt"}), Contains("is a file"));
}

TEST_CASE("run refuses its config as its folder", "[sil]") {
  Sandbox s("config");
  small_config(s);
  CHECK_THAT(refused(s, {"run", "--config", "small.toml", "--out", "small.toml"}), Contains("is the input --config"));
}

TEST_CASE("run refuses a folder that holds its config", "[sil]") {
  Sandbox s("holds");
  fs::create_directories(s / "work");
  small_config(s, "work/small.toml");
  CHECK_THAT(refused(s, {"run", "--config", "work/small.toml", "--out", "work"}), Contains("holds the input --config"));
}

TEST_CASE("run refuses a symbolic link as its folder", "[sil]") {
  Sandbox s("link");
  small_config(s);
  fs::create_directories(s / "elsewhere");
  fs::create_directory_symlink(s / "elsewhere", s / "res");
  CHECK_THAT(refused(s, {"run", "--config", "small.toml", "--out", "res"}), Contains("symbolic link"));
}

TEST_CASE("run refuses an earlier result with a file added", "[sil]") {
  Sandbox s("added");
  small_config(s);
  fake_earlier_result(s / "res");
  write_text(s / "res" / "notes.txt", "my notes on the run");
  CHECK_THAT(refused(s, {"run", "--config", "small.toml", "--out", "res"}), Contains("'notes.txt'"));
}

TEST_CASE("run refuses an earlier result whose manifest lists a path outside it", "[sil]") {
  Sandbox s("manifest-path");
  small_config(s);
  fake_earlier_result(s / "res");
  json m = json::parse(read_text(s / "res" / "adp-manifest.json"));
  m["files"]["../precious.txt"] = {{"bytes", 1}, {"fnv1a64", "0000000000000000"}};
  write_text(s / "res" / "adp-manifest.json", m.dump(2));
  write_text(s / "precious.txt", "x");
  CHECK_THAT(refused(s, {"run", "--config", "small.toml", "--out", "res"}),
             Contains("lists '../precious.txt', which is not a file adp run writes in its folder"));
  CHECK(read_text(s / "precious.txt") == "x");
}

TEST_CASE("run refuses an earlier result with a changed file", "[sil]") {
  Sandbox s("changed");
  small_config(s);
  fake_earlier_result(s / "res");
  write_text(s / "res" / "report.json", "{\"edited\": true}\n");
  CHECK_THAT(refused(s, {"run", "--config", "small.toml", "--out", "res"}), Contains("changed after adp run made it"));
}

TEST_CASE("a config named dot dot is refused before anything is written", "[sil]") {
  Sandbox s("dotdotname");
  write_text(s / "c.toml", edit(small_config_text(), "name = \"example1\"", "name = \"..\""));
  CHECK_THAT(refused(s, {"run", "--config", "c.toml"}), Contains("not a plain file name"));
}

TEST_CASE("a config whose file name is no plain name says how to name it", "[sil]") {
  Sandbox s("stem");
  write_text(s / "my run.toml", edit(small_config_text(), "name = \"example1\"\n", ""));
  const std::string err = refused(s, {"run", "--config", "my run.toml"});
  CHECK_THAT(err, Contains("'my run' (from its file name)"));
  CHECK_THAT(err, Contains("add name = "));
}

TEST_CASE("a second run into a folder being written is refused", "[sil]") {
  Sandbox s("locked");
  small_config(s);
  adp::files::TargetLock held(s / "res");
  const std::string err = refused(s, {"run", "--config", "small.toml", "--out", "res"});
  CHECK_THAT(err, Contains("pid " + std::to_string(::getpid())));
  CHECK_THAT(err, Contains("second adp run"));
}

TEST_CASE("run replaces an earlier result only once the new one is complete", "[sil][slow]") {
  Sandbox s("replace");
  small_config(s);
  // The figure step stands in for plot.py and records what it sees at the
  // end of the run: the earlier result must still be there, whole.
  const fs::path stub = s.capture() / "check-python";
  write_text(stub,
             "#!/usr/bin/python3\nimport os, sys\n"
             "seen = os.path.isfile('res/adp-manifest.json') and os.path.isfile('res/params.bin')\n"
             "open(os.path.join(sys.argv[2], 'earlier.txt'), 'w').write('yes' if seen else 'no')\n");
  fs::permissions(stub, fs::perms::owner_all);
  const std::vector<std::pair<std::string, std::string>> env{{"ADP_PYTHON", stub.string()}};
  const Result first = run_adp(s, {"run", "--config", "small.toml", "--out", "res/"}, env);
  INFO("stderr: " << first.err);
  REQUIRE(first.code == 0);
  CHECK(read_text(s / "res" / "earlier.txt") == "no");
  const std::string blob = read_text(s / "res" / "params.bin");
  const Result second = run_adp(s, {"run", "--config", "small.toml", "--out", "res"}, env);
  INFO("stderr: " << second.err);
  REQUIRE(second.code == 0);
  CHECK(read_text(s / "res" / "earlier.txt") == "yes");
  CHECK(read_text(s / "res" / "params.bin") == blob);  // reruns are bit-identical
  const json manifest = json::parse(read_text(s / "res" / "adp-manifest.json"));
  std::set<std::string> listed, present;
  for (const auto& [k, v] : manifest.at("files").items()) listed.insert(k);
  for (const auto& e : fs::directory_iterator(s / "res")) present.insert(e.path().filename().string());
  present.erase("adp-manifest.json");
  CHECK(listed == present);
  for (const char* f : {"params.bin", "params_example1.hpp", "report.json", "verify.json", "trajectory.csv", "sil.json",
                        "log.csv", "identified.json", "trained.json"})
    CHECK(present.count(f) == 1);
  std::set<std::string> top;
  for (const auto& e : fs::directory_iterator(s.dir())) top.insert(e.path().filename().string());
  CHECK(top == std::set<std::string>{"small.toml", "res"});
}

TEST_CASE("identify refuses an output equal to its log", "[sil][needs:chain]") {
  Sandbox s("idlog");
  copy_chain(s, {"small.toml", "log.csv"});
  CHECK_THAT(refused(s, {"identify", "--config", "small.toml", "--log", "log.csv", "--out", "log.csv"}),
             Contains("is also the input --log"));
  CHECK_THAT(refused(s, {"identify", "--config", "small.toml", "--log", "log.csv", "--out", "./log.csv", "--force"}),
             Contains("adp never writes over its inputs"));
}

TEST_CASE("an output that is a hard link to an input is refused", "[sil][needs:chain]") {
  Sandbox s("hardlink");
  copy_chain(s, {"small.toml", "log.csv", "identified.json"});
  fs::create_hard_link(s / "identified.json", s / "alias.json");
  CHECK_THAT(refused(s, {"train", "--config", "small.toml", "--log", "log.csv", "--identified", "identified.json",
                         "--out", "alias.json"}),
             Contains("is also the input --identified"));
}

TEST_CASE("export refuses a header equal to its blob", "[sil][needs:chain]") {
  Sandbox s("header");
  copy_chain(s, {"small.toml", "identified.json", "trained.json"});
  CHECK_THAT(refused(s, {"export", "--config", "small.toml", "--identified", "identified.json", "--trained",
                         "trained.json", "--out", "p.bin", "--header", "p.bin"}),
             Contains("is the same file as --out"));
  CHECK_THAT(refused(s, {"export", "--config", "small.toml", "--identified", "identified.json", "--trained",
                         "trained.json", "--out", "trained.json"}),
             Contains("is also the input --trained"));
}

TEST_CASE("collect refuses to write over its config", "[sil]") {
  Sandbox s("collectcfg");
  small_config(s);
  CHECK_THAT(refused(s, {"collect", "--config", "small.toml", "--out", "small.toml", "--force"}),
             Contains("is also the input --config"));
}

TEST_CASE("a file adp did not make is replaced only with force", "[sil]") {
  Sandbox s("force");
  small_config(s);
  write_text(s / "data.csv", "t,x\n0,1\n");
  CHECK_THAT(refused(s, {"collect", "--config", "small.toml", "--out", "data.csv"}), Contains("pass --force"));
  const Result r = run_adp(s, {"collect", "--config", "small.toml", "--out", "data.csv", "--force"});
  REQUIRE(r.code == 0);
  CHECK_THAT(read_text(s / "data.csv"), StartsWith("# adp collect: config example1"));
}

TEST_CASE("a file adp made is replaced without force", "[sil]") {
  Sandbox s("ours");
  small_config(s);
  REQUIRE(run_adp(s, {"collect", "--config", "small.toml", "--out", "log.csv", "--samples", "200"}).code == 0);
  const Result r = run_adp(s, {"collect", "--config", "small.toml", "--out", "log.csv", "--samples", "300"});
  INFO("stderr: " << r.err);
  REQUIRE(r.code == 0);
  CHECK(line_count(read_text(s / "log.csv")) == 302);
}

TEST_CASE("a file adp made and then made read-only or given to another user is replaced only with force", "[sil]") {
  Sandbox s("readonly");
  small_config(s);
  const std::vector<std::string> collect{"collect", "--config", "small.toml", "--out", "log.csv", "--samples", "200"};
  REQUIRE(run_adp(s, collect).code == 0);
  fs::permissions(s / "log.csv", fs::perms::owner_read | fs::perms::group_read | fs::perms::others_read);
  CHECK_THAT(refused(s, collect), Contains("log.csv' is read-only: make it writable"));
  std::vector<std::string> forced = collect;
  forced.emplace_back("--force");
  REQUIRE(run_adp(s, forced).code == 0);
  if (::geteuid() == 0) {  // only root can give a file away
    REQUIRE(::chown((s / "log.csv").c_str(), 4321, 4321) == 0);
    CHECK_THAT(refused(s, collect), Contains("is a file of another user (uid 4321)"));
    REQUIRE(run_adp(s, forced).code == 0);
  }
}

TEST_CASE("run refuses a read-only folder or another user's and keeps it", "[sil]") {
  Sandbox s("readonlydir");
  small_config(s);
  fs::create_directories(s / "res");
  fs::permissions(s / "res", fs::perms::owner_read | fs::perms::owner_exec);
  CHECK_THAT(refused(s, {"run", "--config", "small.toml", "--out", "res"}), Contains("is a read-only folder"));
  CHECK((fs::status(s / "res").permissions() & fs::perms::owner_write) == fs::perms::none);
  if (::geteuid() == 0) {
    fs::permissions(s / "res", fs::perms::owner_all);
    REQUIRE(::chown((s / "res").c_str(), 4321, 4321) == 0);
    CHECK_THAT(refused(s, {"run", "--config", "small.toml", "--out", "res"}),
               Contains("is a folder of another user (uid 4321)"));
    struct stat st {};
    REQUIRE(::lstat((s / "res").c_str(), &st) == 0);
    CHECK(st.st_uid == 4321u);
  }
}

TEST_CASE("a file adp made and the user edited since is replaced only with force", "[sil][needs:chain]") {
  Sandbox s("edited");
  copy_chain(s, {"identified.json", "log.csv"});
  const std::string cfg = (chain() / "small.toml").string(), log = (chain() / "log.csv").string();
  const std::vector<std::string> identify{"identify", "--config", cfg, "--log", log, "--out", "identified.json"};
  // Reformatted only (the same JSON, every whole number written without
  // its ".0", as jq does): replaced.
  json whole = json::parse(read_text(s / "identified.json"));
  const std::function<void(json&)> integers = [&integers](json& v) {
    if (v.is_number_float() && v.get<double>() == std::floor(v.get<double>()) && std::abs(v.get<double>()) < 1e15)
      v = static_cast<long long>(v.get<double>());
    if (v.is_structured())
      for (json& e : v) integers(e);
  };
  integers(whole);
  REQUIRE(whole.dump() != json::parse(read_text(s / "identified.json")).dump());
  write_text(s / "identified.json", whole.dump());
  REQUIRE(run_adp(s, identify).code == 0);
  // A value changed: refused, and the file kept.
  json id = json::parse(read_text(s / "identified.json"));
  id.at("dead_zone").at(0)["note"] = "checked on the bench";
  write_text(s / "identified.json", id.dump(2));
  const std::string edited = read_text(s / "identified.json");
  CHECK_THAT(refused(s, identify), Contains("'identified.json' is an output of adp identify that was edited since") &&
                                       Contains("pass --force"));
  CHECK(read_text(s / "identified.json") == edited);
  // A comment appended to a data log, or its line ends made CRLF: refused.
  const std::vector<std::string> collect{"collect", "--config", cfg, "--out", "log.csv", "--samples", "200"};
  const std::string original = read_text(s / "log.csv");
  write_text(s / "log.csv", original + "# pump replaced after this run\n");
  CHECK_THAT(refused(s, collect), Contains("'log.csv' is an output of adp collect that was edited since"));
  std::string crlf;
  for (const char ch : original) crlf += ch == '\n' ? std::string("\r\n") : std::string(1, ch);
  write_text(s / "log.csv", crlf);
  CHECK_THAT(refused(s, collect), Contains("that was edited since"));
  // CR line ends, a space after the tag, the tag damaged, the file cut after
  // its first line: each an edit.
  std::string cr = original;
  for (char& ch : cr) ch = ch == '\n' ? '\r' : ch;
  const std::string first = original.substr(0, original.find('\n'));
  std::string carriage = original;
  carriage.insert(first.size(), "\r");  // a CR after the tag
  std::string renamed = original;
  renamed.replace(renamed.find(", seed "), 7, ", Seed ");  // the first line's own text, before its tag
  for (const std::string& text :
       {cr, carriage, renamed, first + " \n" + original.substr(first.size() + 1),
        first.substr(0, first.size() - 2) + "zz]\n" + original.substr(first.size() + 1), first, first + "\n"}) {
    write_text(s / "log.csv", text);
    CHECK_THAT(refused(s, collect), Contains("that was edited since"));
    CHECK(read_text(s / "log.csv") == text);
  }
  // A JSON content hash of another type: an edit too.
  json typed = json::parse(edited);
  typed.at("provenance")["content"] = 5;
  write_text(s / "identified.json", typed.dump());
  CHECK_THAT(refused(s, identify), Contains("that was edited since"));
  write_text(s / "identified.json", edited);
  // The export's header, edited: refused; --force replaces each.
  const std::vector<std::string> exporting{"export",
                                           "--config",
                                           cfg,
                                           "--identified",
                                           (chain() / "identified.json").string(),
                                           "--trained",
                                           (chain() / "trained.json").string(),
                                           "--out",
                                           "p.bin"};
  REQUIRE(run_adp(s, exporting).code == 0);
  write_text(s / "params_example1.hpp", read_text(s / "params_example1.hpp") + "// tuned\n");
  CHECK_THAT(refused(s, exporting), Contains("'params_example1.hpp' is an output of adp export that was edited since"));
  for (std::vector<std::string> args : {identify, collect, exporting}) {
    args.push_back("--force");
    CHECK(run_adp(s, args).code == 0);
  }
  CHECK(read_text(s / "identified.json") != edited);
}

TEST_CASE("an output of another verb is replaced only with force", "[sil][needs:chain]") {
  Sandbox s("other-verb");
  copy_chain(s, {"trained.json", "log.csv"});
  const std::string trained = read_text(s / "trained.json"), log = read_text(s / "log.csv");
  const std::string cfg = (chain() / "small.toml").string(), params = (chain() / "params.bin").string();
  CHECK_THAT(refused(s, {"sil", "--config", cfg, "--params", params, "--json", "trained.json"}),
             Contains("'trained.json' is an output of adp train, which adp sil would replace") && Contains("--force"));
  CHECK_THAT(refused(s, {"sil", "--config", cfg, "--params", params, "--csv", "log.csv"}),
             Contains("'log.csv' is an output of adp collect, which adp sil would replace"));
  CHECK_THAT(refused(s, {"inspect", params, "--json", "trained.json"}),
             Contains("an output of adp train, which adp inspect would replace"));
  // An adp file of another kind names its maker too, and is never replaced
  // by a verb writing this kind without --force, the same verb or not.
  CHECK_THAT(refused(s, {"collect", "--config", cfg, "--out", "trained.json"}),
             Contains("'trained.json' is an output of adp train (a JSON file), not of this kind") &&
                 Contains("--force"));
  CHECK_THAT(refused(s, {"sil", "--config", cfg, "--params", params, "--json", "log.csv"}),
             Contains("'log.csv' is an output of adp collect (a CSV file), not of this kind"));
  CHECK(read_text(s / "trained.json") == trained);
  CHECK(read_text(s / "log.csv") == log);
  // The same verb replaces its own; --force any.
  REQUIRE(run_adp(s, {"sil", "--config", cfg, "--params", params, "--json", "s.json", "--steps", "5"}).code == 0);
  CHECK(run_adp(s, {"sil", "--config", cfg, "--params", params, "--json", "s.json", "--steps", "6"}).code == 0);
  CHECK(run_adp(s, {"sil", "--config", cfg, "--params", params, "--json", "trained.json", "--force"}).code == 0);
}

TEST_CASE("an output name with no room for its temporary file is refused before the work", "[sil][needs:chain]") {
  Sandbox s("long-name");
  const std::string name = std::string(240, 'L') + ".json";  // legal, but its temporary sibling would not be
  const std::string err = refused(s, {"identify", "--config", (chain() / "small.toml").string(), "--log",
                                      (chain() / "log.csv").string(), "--out", name});
  CHECK_THAT(err, Contains("--out: the name") && Contains("has 245 bytes, more than the") &&
                      Contains("it writes a temporary file beside it"));
  CHECK_THAT(refused(s, {"run", "--config", (chain() / "small.toml").string(), "--out", std::string(240, 'D')}),
             Contains("has 240 bytes"));
}

TEST_CASE("run's default folder takes a plain name from the log's file name", "[sil][needs:chain]") {
  Sandbox s("default-name");
  fs::copy_file(chain() / "log.csv", s / "my log\n$(x);1.csv");
  fs::copy_file(chain() / "small.toml", s / "small.toml");
  const Result r = run_adp(s, {"run", "--config", "small.toml", "--log", "my log\n$(x);1.csv"});
  INFO("stderr: " << r.err);
  REQUIRE(r.code == 0);
  CHECK(fs::is_directory(s / "out" / "example1-my_log___x__1"));  // the space, newline, $, (, ) and ; each a _
}

TEST_CASE("a report over a JSON file of the user is refused", "[sil][needs:chain]") {
  Sandbox s("json");
  write_text(s / "results.json", "{\"mine\": true}\n");
  CHECK_THAT(refused(s, {"sil", "--config", (chain() / "small.toml").string(), "--params",
                         (chain() / "params.bin").string(), "--json", "results.json"}),
             Contains("no \"provenance\" record of adp"));
}

TEST_CASE("a folder or a link or a path ending in a slash is no file output", "[sil]") {
  Sandbox s("shapes");
  small_config(s);
  fs::create_directories(s / "dir");
  write_text(s / "target.csv", "# adp collect: an adp log\n");
  fs::create_symlink(s / "target.csv", s / "link.csv");
  CHECK_THAT(refused(s, {"collect", "--config", "small.toml", "--out", "dir"}), Contains("is a folder"));
  CHECK_THAT(refused(s, {"collect", "--config", "small.toml", "--out", "new.csv/"}), Contains("names a folder"));
  CHECK_THAT(refused(s, {"collect", "--config", "small.toml", "--out", "link.csv"}), Contains("symbolic link"));
  CHECK_THAT(refused(s, {"collect", "--config", "small.toml", "--out", "nowhere/log.csv"}),
             Contains("the folder") && Contains("does not exist"));
}
