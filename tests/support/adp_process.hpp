// What the end-to-end safety tests share: the adp program run with an
// argument vector (fork and exec, never a shell, so the test itself cannot
// be what interprets a path), a fresh folder per test, a snapshot of every
// file under a folder (to prove nothing outside an output changed), and the
// small config the fast runs use.
#pragma once

#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "files.hpp"

namespace test_support {

namespace fs = std::filesystem;

inline fs::path source_dir() { return env("ADP_SOURCE_DIR"); }
inline fs::path build_dir() { return env("ADP_BUILD_DIR"); }
inline fs::path adp_binary() { return build_dir() / "tools" / "adp"; }

// A fresh folder under the system temp directory, removed afterwards; the
// captured output of the programs goes to a sibling folder.
class Sandbox {
 public:
  explicit Sandbox(const std::string& tag) {
    static std::atomic<int> counter{0};
    root_ = fs::temp_directory_path() /
            ("adp-safety-" + std::to_string(::getpid()) + "-" + std::to_string(counter++) + "-" + tag);
    fs::remove_all(root_);
    fs::create_directories(root_ / "work");
    fs::create_directories(root_ / "capture");
  }
  ~Sandbox() {
    std::error_code ec;
    fs::remove_all(root_, ec);
  }
  Sandbox(const Sandbox&) = delete;
  Sandbox& operator=(const Sandbox&) = delete;

  fs::path dir() const { return root_ / "work"; }
  fs::path operator/(const std::string& name) const { return dir() / name; }
  fs::path capture() const { return root_ / "capture"; }

 private:
  fs::path root_;
};

struct Result {
  int code = -1;   // exit status, or -1 if killed
  int signal = 0;  // the signal that killed it
  std::string out, err;
};

// A started adp process; wait() collects it.
class Process {
 public:
  Process(const std::vector<std::string>& args, const fs::path& cwd, const fs::path& capture,
          const std::vector<std::pair<std::string, std::string>>& env_set = {})
      : out_(capture / ("stdout-" + std::to_string(counter()))),
        err_(capture / ("stderr-" + std::to_string(counter()))) {
    std::vector<std::string> argv{adp_binary().string()};
    argv.insert(argv.end(), args.begin(), args.end());
    pid_ = ::fork();
    if (pid_ < 0) throw std::runtime_error("fork failed");
    if (pid_ == 0) {
      if (::chdir(cwd.c_str()) != 0) ::_exit(126);
      const int o = ::open(out_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      const int e = ::open(err_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      const int n = ::open("/dev/null", O_RDONLY);
      if (o < 0 || e < 0 || n < 0) ::_exit(126);
      ::dup2(n, 0);
      ::dup2(o, 1);
      ::dup2(e, 2);
      for (const auto& [k, v] : env_set) ::setenv(k.c_str(), v.c_str(), 1);
      std::vector<char*> cargv;
      for (const std::string& a : argv) cargv.push_back(const_cast<char*>(a.c_str()));
      cargv.push_back(nullptr);
      ::execv(cargv[0], cargv.data());
      ::_exit(127);
    }
  }
  ~Process() {
    if (pid_ > 0) {
      ::kill(pid_, SIGKILL);
      int st = 0;
      ::waitpid(pid_, &st, 0);
    }
  }
  Process(const Process&) = delete;
  Process& operator=(const Process&) = delete;

  int pid() const { return pid_; }
  void signal(int sig) const { ::kill(pid_, sig); }
  Result wait() {
    int st = 0;
    while (::waitpid(pid_, &st, 0) < 0) {
    }
    pid_ = -1;
    Result r;
    if (WIFEXITED(st)) r.code = WEXITSTATUS(st);
    if (WIFSIGNALED(st)) r.signal = WTERMSIG(st);
    r.out = read_text(out_);
    r.err = read_text(err_);
    return r;
  }
  std::string err_so_far() const {
    std::error_code ec;
    return fs::exists(err_, ec) ? read_text(err_) : std::string();
  }

 private:
  static int counter() {
    static std::atomic<int> c{0};
    return c++;
  }
  fs::path out_, err_;
  int pid_ = -1;
};

// Runs adp with args in cwd, waits.
inline Result run_adp(const std::vector<std::string>& args, const fs::path& cwd, const fs::path& capture,
                      const std::vector<std::pair<std::string, std::string>>& env_set = {}) {
  Process p(args, cwd, capture, env_set);
  return p.wait();
}
inline Result run_adp(const Sandbox& s, const std::vector<std::string>& args,
                      const std::vector<std::pair<std::string, std::string>>& env_set = {}) {
  return run_adp(args, s.dir(), s.capture(), env_set);
}

// Polls until pred() holds or the time runs out; returns pred().
template <class F>
bool eventually(F&& pred, double seconds) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < end) {
    if (pred()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return pred();
}

// Every entry under root (files with their bytes and mode, folders, links),
// by path relative to root.
inline std::map<std::string, std::string> snapshot(const fs::path& root) {
  std::map<std::string, std::string> out;
  for (auto it = fs::recursive_directory_iterator(root); it != fs::recursive_directory_iterator(); ++it) {
    const fs::path rel = fs::relative(it->path(), root);
    struct stat st;
    ::lstat(it->path().c_str(), &st);
    std::string what = std::to_string(st.st_mode) + ":";
    if (S_ISREG(st.st_mode)) what += read_text(it->path());
    if (S_ISLNK(st.st_mode)) what += fs::read_symlink(it->path()).string();
    out[rel.string()] = what;
  }
  return out;
}

// The entries that differ between two snapshots (added, removed or changed).
inline std::vector<std::string> differences(const std::map<std::string, std::string>& a,
                                            const std::map<std::string, std::string>& b) {
  std::vector<std::string> out;
  for (const auto& [k, v] : a)
    if (b.count(k) == 0 || b.at(k) != v) out.push_back(k);
  for (const auto& [k, v] : b)
    if (a.count(k) == 0) out.push_back(k);
  return out;
}

inline std::size_t line_count(const std::string& s) {
  std::size_t n = 0;
  for (char c : s) n += c == '\n' ? 1 : 0;
  return n;
}

// text with the single occurrence of `from` replaced (throws if it is not
// there exactly once, so a changed shipped config fails instead of testing
// nothing).
inline std::string edit(const std::string& text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  if (at == std::string::npos || text.find(from, at + 1) != std::string::npos)
    throw std::runtime_error("edit: '" + from + "' is not in the text exactly once");
  return text.substr(0, at) + to + text.substr(at + from.size());
}

inline std::string example1_text() { return read_text(source_dir() / "configs" / "example1.toml"); }

// example1.toml with small sizes, so a whole run takes seconds.
inline std::string small_config_text() {
  std::string s = example1_text();
  s = edit(s, "[collect]\nsamples = 4000", "[collect]\nsamples = 1500");
  s = edit(s, "iterations = 50\nsamples = 1000", "iterations = 5\nsamples = 300");
  s = edit(s, "grid = 7", "grid = 2");
  return s;
}

// The folder the fixtures of a test file share (built by its setup case).
inline fs::path fixture_dir(const std::string& name) { return build_dir() / "test-fixtures" / name; }

}  // namespace test_support

namespace test_support {

// The small-config chain collect -> identify -> train -> export, one verb at
// a time, built into dir (whole: in a sibling folder, then renamed).
inline void build_chain(const fs::path& dir) {
  const fs::path tmp = dir.string() + ".building-" + std::to_string(::getpid());
  fs::remove_all(tmp);
  fs::create_directories(tmp);
  write_text(tmp / "small.toml", small_config_text());
  const fs::path capture = tmp / "capture";
  fs::create_directories(capture);
  const std::vector<std::vector<std::string>> steps{{"collect", "--config", "small.toml", "--out", "log.csv"},
                                                    {"identify", "--config", "small.toml", "--log", "log.csv", "--out",
                                                     "identified.json"},
                                                    {"train", "--config", "small.toml", "--log", "log.csv",
                                                     "--identified", "identified.json", "--out", "trained.json"},
                                                    {"export", "--config", "small.toml", "--identified",
                                                     "identified.json", "--trained", "trained.json", "--out",
                                                     "params.bin"}};
  for (const auto& s : steps) {
    const Result r = run_adp(s, tmp, capture);
    if (r.code != 0) throw std::runtime_error("fixture: adp " + s[0] + " failed: " + r.err);
  }
  fs::remove_all(capture);
  fs::remove_all(dir);
  fs::rename(tmp, dir);
}

// The shared chain (CTest fixture "chain", set up by test_output_safety);
// built here if missing, so a test binary also runs on its own.
inline const fs::path& chain() {
  static const fs::path d = [] {
    const fs::path dir = fixture_dir("chain");
    if (!fs::exists(dir / "params.bin")) build_chain(dir);
    return dir;
  }();
  return d;
}

}  // namespace test_support
