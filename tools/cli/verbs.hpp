#pragma once

#include <CLI/CLI.hpp>

namespace adp::cli {

// Adds every verb (collect, identify, train, export, sil, verify, run, ...)
// with its options and --help to the application.
void register_verbs(CLI::App& app);

}  // namespace adp::cli
