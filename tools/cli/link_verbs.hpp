// adp monitor (telemetry of the real-time application, live or from a
// capture) and adp update (a parameter blob to the running firmware); see
// docs/realtime.md.
#pragma once

#include <CLI/CLI.hpp>

namespace adp::cli {

void register_link_verbs(CLI::App& app);

}  // namespace adp::cli
