// Child processes and the files the CLI ships beside itself. A child gets
// an argument vector (posix_spawn), never a shell string, so no path or
// name is ever interpreted by a shell.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace adp::cli {

// Runs argv[0] (found on PATH when it has no '/') with arguments argv[1..],
// its stdout and stderr appended to log_path (created if missing), and
// waits. Returns the exit status; a child killed by a signal is 128 + the
// signal number. Throws std::runtime_error when it cannot be started.
int run_program(const std::vector<std::string>& argv, const std::filesystem::path& log_path);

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
