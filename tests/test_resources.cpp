// labels: per-case
// Bounded resources: input files have size limits named in the error
// (--max-input-mb raises them) and must be regular files; a long log is
// subsampled for identification and the output says so; a setting whose
// memory exceeds what is free is refused with the estimate, one that would
// take hours is warned about before the work starts; long stages show a
// progress line on a terminal and nothing otherwise.
#include <catch2/catch.hpp>

#include <poll.h>
#include <pty.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "support/adp_process.hpp"
#include "support/refusal.hpp"

namespace fs = std::filesystem;
using Catch::Matchers::Contains;
using Catch::Matchers::StartsWith;
using nlohmann::json;
using namespace test_support;

namespace {

// Runs adp with its stderr and stdout on a pseudo-terminal; returns all it wrote there.
std::string on_terminal(const std::vector<std::string>& args, const fs::path& cwd) {
  int master = -1;
  const pid_t pid = ::forkpty(&master, nullptr, nullptr, nullptr);
  REQUIRE(pid >= 0);
  if (pid == 0) {
    if (::chdir(cwd.c_str()) != 0) ::_exit(126);
    std::vector<std::string> argv{adp_binary().string()};
    argv.insert(argv.end(), args.begin(), args.end());
    std::vector<char*> cargv;
    for (const std::string& a : argv) cargv.push_back(const_cast<char*>(a.c_str()));
    cargv.push_back(nullptr);
    ::execv(cargv[0], cargv.data());
    ::_exit(127);
  }
  std::string out;
  char buf[4096];
  while (true) {
    const ssize_t n = ::read(master, buf, sizeof buf);
    if (n <= 0) break;  // EIO once the child has closed the terminal
    out.append(buf, static_cast<std::size_t>(n));
  }
  int st = 0;
  ::waitpid(pid, &st, 0);
  ::close(master);
  CHECK(WIFEXITED(st));
  CHECK(WEXITSTATUS(st) == 0);
  return out;
}

}  // namespace

TEST_CASE("an input over its size limit is refused naming the limit and max-input-mb raises it", "[sil]") {
  Sandbox s("limit");
  write_text(s / "big.toml", small_config_text() + "\n" + std::string(1500000, '#') + "\n");
  CHECK_THAT(refused(s, {"collect", "--config", "big.toml", "--out", "l.csv"}),
             Contains("config 'big.toml' is 1.5 MB, more than the limit of 1.0 MB (--max-input-mb raises it)"));
  const Result r = run_adp(s, {"collect", "--config", "big.toml", "--out", "l.csv", "--max-input-mb", "2"});
  INFO("stderr: " << r.err);
  CHECK(r.code == 0);
  CHECK(fs::exists(s / "l.csv"));
}

TEST_CASE("a device or a FIFO is refused as an input", "[sil][needs:chain]") {
  Sandbox s("device");
  REQUIRE(::mkfifo((s / "pipe.bin").c_str(), 0644) == 0);
  const std::string cfg = (chain() / "small.toml").string();
  CHECK_THAT(refused(s, {"sil", "--config", cfg, "--params", "/dev/zero"}),
             Contains("parameter blob '/dev/zero' is not a regular file"));
  CHECK_THAT(refused(s, {"sil", "--config", cfg, "--params", "pipe.bin"}), Contains("is not a regular file"));
  CHECK_THAT(refused(s, {"collect", "--config", "/dev/zero", "--out", "l.csv"}), Contains("is not a regular file"));
}

TEST_CASE("a long log is subsampled for identification and the output says so", "[sil][needs:chain]") {
  Sandbox s("subsample");
  write_text(s / "c.toml", edit(small_config_text(), "[collect]\n", "[collect]\nmax_transitions = 600\n"));
  const Result r =
      run_adp(s, {"identify", "--config", "c.toml", "--log", (chain() / "log.csv").string(), "--out", "id.json"});
  INFO("stderr: " << r.err);
  REQUIRE(r.code == 0);
  CHECK_THAT(r.out, Contains("the log has 1500 transitions; identification used 600 of them"));
  const json id = json::parse(read_text(s / "id.json"));
  CHECK(id.at("data").at("log_transitions") == 1500);
  CHECK(id.at("data").at("used_transitions") == 600);
  CHECK(id.at("model").at("train_samples").get<int>() + id.at("model").at("holdout_samples").get<int>() == 600);
}

TEST_CASE("a setting that needs more memory than is free is refused with the estimate", "[sil]") {
  Sandbox s("memory");
  write_text(s / "c.toml", small_config_text());
  CHECK_THAT(refused(s, {"collect", "--config", "c.toml", "--out", "l.csv", "--samples", "1000000"},
                     {{"ADP_MEMORY_AVAILABLE_MB", "5"}}),
             Contains("collect would need about 192.0 MB of memory (1000000 transitions), more than the 5.0 MB "
                      "available"));
}

TEST_CASE("a warm-up is held against memory by the ticks it records and not by its length", "[sil][needs:chain]") {
  Sandbox s("warmup-memory");
  const std::string cfg = (chain() / "small.toml").string(), blob = (chain() / "params.bin").string();
  // 2 million warm-up ticks keep no record (the estimate was 448 B a tick, 896 MB).
  const Result r = run_adp(s, {"sil", "--config", cfg, "--params", blob, "--warmup", "2000000", "--json", "s.json"},
                           {{"ADP_MEMORY_AVAILABLE_MB", "50"}});
  INFO("stderr: " << r.err);
  CHECK(r.code == 0);
  // A recorded run of a million ticks holds them.
  CHECK_THAT(refused(s, {"sil", "--config", cfg, "--params", blob, "--steps", "1000000", "--json", "t.json"},
                     {{"ADP_MEMORY_AVAILABLE_MB", "50"}}),
             Contains("sil would need about") && Contains("(1000000 ticks), more than the 50.0 MB available"));
}

TEST_CASE("a setting that would take hours is warned about before the work starts", "[sil]") {
  Sandbox s("hours");
  std::string t = edit(small_config_text(), "iterations = 5\nsamples = 300", "iterations = 100000\nsamples = 2000");
  write_text(s / "c.toml", edit(t, "samples = 1500", "samples = 3000"));
  const auto before = snapshot(s.dir());
  Process p({"run", "--config", "c.toml", "--out", "res"}, s.dir(), s.capture());
  const bool warned = eventually([&] { return p.err_so_far().find("\n") != std::string::npos; }, 20.0);
  REQUIRE(warned);
  const std::string warning = p.err_so_far();
  p.signal(SIGTERM);
  const Result r = p.wait();
  INFO("stderr: " << r.err);
  CHECK_THAT(warning, StartsWith("adp: warning: this may take about") && Contains("train: 100000 iterations"));
  CHECK(r.signal == SIGTERM);
  for (const std::string& d : differences(before, snapshot(s.dir()))) FAIL_CHECK("left behind: " << d);
}

TEST_CASE("long stages show progress on a terminal and nothing otherwise", "[sil][needs:chain]") {
  Sandbox s("progress");
  const std::vector<std::string> args{
      "identify", "--config", (chain() / "small.toml").string(), "--log", (chain() / "log.csv").string(),
      "--out",    "id.json"};
  const std::string tty = on_terminal(args, s.dir());
  // (The linear dead-zone's gain fits before a first step, so only the model shows.)
  CHECK_THAT(tty, Contains("\r\x1b[Kidentify: model fit, step 1/200"));
  CHECK_THAT(tty, Contains("\r\x1b[K"
                           "identify: {"));  // the line is cleared before the verb's own output
  fs::remove(s / "id.json");
  const Result r = run_adp(s, args);
  CHECK(r.code == 0);
  CHECK(r.err.empty());
  CHECK(r.out.find('\r') == std::string::npos);
  CHECK(line_count(r.out) == 1);
}
