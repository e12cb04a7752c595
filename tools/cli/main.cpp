// adp: the host toolchain's command line. One verb per arrow of the data
// flow; `run` chains them. Every error ends as one line on stderr and a
// non-zero exit; outputs are written whole or not at all, and a SIGINT,
// SIGTERM or SIGHUP removes what was being written before adp stops.
#include <CLI/CLI.hpp>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <exception>
#include <functional>
#include <string>

#include "adp/files/files.hpp"
#include "resources.hpp"
#include "text.hpp"
#include "verbs.hpp"

namespace {

void on_signal(int sig, bool removed) {
  adp::cli::Progress::clear_line();
  std::fprintf(stderr, "adp: error: stopped by signal %d (%s)%s\n", sig, strsignal(sig),
               removed ? "; the outputs it was writing were removed" : "");
  std::fflush(stderr);
}

int fail(int code, const std::string& what) {
  if (adp::files::stopping()) adp::files::wait_for_cleanup();  // its line is the one to print
  adp::cli::Progress::clear_line();
  std::fprintf(stderr, "adp: error: %s\n", adp::cli::printable(what, 2000).c_str());
  return code;
}

}  // namespace

int main(int argc, char** argv) try {
  adp::files::install_signal_cleanup(on_signal);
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
    if (!known) return fail(2, "unknown verb '" + std::string(argv[1]) + "' (one of: " + verbs + ")");
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    return fail(2, std::string(e.what()) + " (see adp --help)");
  } catch (const std::bad_alloc&) {
    return fail(1, "out of memory");
  } catch (const std::exception& e) {
    return fail(1, e.what());
  }
  if (adp::files::stopping()) adp::files::wait_for_cleanup();
  return 0;
} catch (...) {  // thrown while setting up the verbs or reporting an error: still one line
  std::fputs("adp: error: unexpected failure\n", stderr);
  return 1;
}
