// adp: the host toolchain's command line. One verb per arrow of the data
// flow; `run` chains them. Every error ends as one line on stderr and a
// non-zero exit; outputs are written whole or not at all.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>
#include <string>

#include "verbs.hpp"

int main(int argc, char** argv) {
  CLI::App app{"adp: learn a near-optimal dead-zone controller from data (iterative HDP) and run it"};
  app.require_subcommand(1);
  app.set_help_all_flag("--help-all", "Help for every verb");
  adp::cli::register_verbs(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "adp: error: %s (see adp --help)\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "adp: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
