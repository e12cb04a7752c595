#include "process.hpp"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <stdexcept>

#include "adp/files/files.hpp"

extern char** environ;

namespace adp::cli {

namespace fs = std::filesystem;

std::string ChildExit::text() const {
  if (signal != 0) return "killed by signal " + std::to_string(signal) + " (" + strsignal(signal) + ")";
  return "exit " + std::to_string(code);
}

ChildExit run_program(const std::vector<std::string>& argv, const fs::path& log_path) {
  if (argv.empty()) throw std::runtime_error("run_program: no program given");
  std::vector<char*> args;
  args.reserve(argv.size() + 1);
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  const std::string log = log_path.string();
  // No O_CLOEXEC here: the file becomes the child's stdout, which must
  // survive its exec (also when adp's own stdout is closed and the open
  // lands on descriptor 1 itself).
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
  posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
  posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  // adp blocks the signals its cleanup thread takes; the child must not
  // inherit that mask (a Ctrl-C must stop it too).
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  sigset_t none, defaults;
  sigemptyset(&none);
  sigemptyset(&defaults);
  for (const int s : files::cleanup_signals()) sigaddset(&defaults, s);
  posix_spawnattr_setsigmask(&attr, &none);
  posix_spawnattr_setsigdefault(&attr, &defaults);
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETSIGMASK | POSIX_SPAWN_SETSIGDEF);
  pid_t pid = 0;
  const int rc = posix_spawnp(&pid, args[0], &actions, &attr, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  posix_spawnattr_destroy(&attr);
  if (rc != 0) throw std::runtime_error("cannot start " + argv[0] + ": " + std::strerror(rc));
  files::set_running_child(pid);
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) {
      files::set_running_child(0);
      throw std::runtime_error("waiting for " + argv[0] + ": " + std::strerror(errno));
    }
  }
  files::set_running_child(0);
  ChildExit out;
  if (WIFEXITED(status)) out.code = WEXITSTATUS(status);
  else if (WIFSIGNALED(status)) out.signal = WTERMSIG(status);
  else out.code = 1;
  return out;
}

fs::path program_dir() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (ec) throw std::runtime_error("cannot find the running executable: " + ec.message());
  return exe.parent_path();
}

fs::path find_script(const std::string& name) {
  const fs::path dir = program_dir();
  const fs::path beside = dir / "python" / name;
  const fs::path installed = dir.parent_path() / "share" / "adp" / "python" / name;
  const fs::path build_tree = fs::path(ADP_BUILD_SCRIPT_DIR) / name;
  for (const fs::path& p : {beside, installed, build_tree}) {
    std::error_code ec;
    if (fs::is_regular_file(p, ec)) return p;
  }
  throw std::runtime_error(name + " not found (looked for " + beside.string() + ", " + installed.string() + " and " +
                           build_tree.string() + ")");
}

std::string python_interpreter() {
  const char* p = std::getenv("ADP_PYTHON");
  return p != nullptr && *p != '\0' ? std::string(p) : std::string("/usr/bin/python3");
}

}  // namespace adp::cli
