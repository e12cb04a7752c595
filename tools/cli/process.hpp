// Child processes and the files the CLI ships beside itself. A child gets
// an argument vector (posix_spawn), never a shell string, so no path or
// name is ever interpreted by a shell: spaces, quotes, '$', backslashes and
// any other bytes reach it as they are.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace adp::cli {

// How a child ended: its exit code, or the signal that killed it.
struct ChildExit {
  int code = 0;
  int signal = 0;
  bool ok() const { return code == 0 && signal == 0; }
  std::string text() const;  // "exit 1", "killed by signal 9 (Killed)"
};

// Runs argv[0] (found on PATH when it has no '/') with arguments argv[1..],
// its stdout and stderr appended to log_path (created if missing), stdin
// from /dev/null, and waits. The child starts with no signal blocked and
// the signals adp takes over (files::install_signal_cleanup) at their
// defaults; it inherits no file adp opened (they are all close-on-exec).
// While it runs, a SIGINT/SIGTERM/SIGHUP to adp stops it before the cleanup.
// Throws std::runtime_error when it cannot be started.
ChildExit run_program(const std::vector<std::string>& argv, const std::filesystem::path& log_path);

// The folder holding the running executable.
std::filesystem::path program_dir();

// A script shipped with the CLI: python/<name> beside the executable (the
// build tree: build/<preset>/tools/python), ../share/adp/python/<name> (an
// installed tree), else the build tree's copy (for programs outside
// build/<preset>/tools that link the CLI library, such as the tests).
// Throws naming the places it looked.
std::filesystem::path find_script(const std::string& name);

// The Python interpreter for the figure scripts: $ADP_PYTHON, else
// /usr/bin/python3 (Debian's, which has matplotlib).
std::string python_interpreter();

}  // namespace adp::cli
