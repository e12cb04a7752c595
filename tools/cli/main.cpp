// adp: the host toolchain's command line. One verb per arrow of the data
// flow; `run` chains them. Every error ends as one line on stderr and a
// non-zero exit; outputs are written whole or not at all.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>
#include <functional>
#include <string>

#include "verbs.hpp"

int main(int argc, char** argv) {
  CLI::App app{"adp: learn a near-optimal dead-zone controller from data (iterative HDP) and run it"};
  app.require_subcommand(1);
  app.set_help_all_flag("--help-all", "Help for every verb");
  adp::cli::register_verbs(app);
  // CLI11 reports an unknown verb only as "A subcommand is required": name it.
  if (argc > 1 && argv[1][0] != '-') {
    const std::function<bool(const CLI::App*)> every;
    bool known = false;
    std::string verbs;
    for (const CLI::App* s : static_cast<const CLI::App&>(app).get_subcommands(every)) {
      known = known || s->check_name(argv[1]);
      verbs += (verbs.empty() ? "" : ", ") + s->get_name();
    }
    if (!known) {
      std::fprintf(stderr, "adp: error: unknown verb '%s' (one of: %s)\n", argv[1], verbs.c_str());
      return 2;
    }
  }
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
