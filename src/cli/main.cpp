// hexconform: STL to conformal hex-dominant mesh. This file only dispatches to subcommands.
#include <csignal>
#include <cstdio>
#include <exception>
#include <iostream>

#include "cli/command.h"
#include "util/atomic_file.h"
#include "util/error.h"

namespace hc::cli {
std::vector<Registrar>& registrars() {
  static std::vector<Registrar> r;
  return r;
}
}  // namespace hc::cli

namespace {
extern "C" void on_signal(int sig) {
  hc::remove_pending_temp_files();
  std::signal(sig, SIG_DFL);
  std::raise(sig);
}
}  // namespace

int main(int argc, char** argv) {
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  CLI::App app{"hexconform: closed STL surface to a conformal hex-dominant mesh of hexes, prisms and tets "
               "(no pyramid, no quad face touching triangles)"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "hexconform 0.1.0");
  std::vector<hc::cli::Command> commands;
  for (auto r : hc::cli::registrars()) commands.push_back(r(app));
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : 2;  // usage errors are exit 2 by contract
  }
  for (auto& c : commands) {
    if (!c.app->parsed()) continue;
    try {
      return c.run();
    } catch (const hc::Error& e) {
      std::cerr << "hexconform " << c.app->get_name() << ": error: " << e.what() << "\n";
      return hc::exit_code(e.kind());
    } catch (const std::bad_alloc&) {
      std::cerr << "hexconform " << c.app->get_name() << ": error: out of memory\n";
      return 3;
    } catch (const std::exception& e) {
      std::cerr << "hexconform " << c.app->get_name() << ": internal error: " << e.what() << "\n";
      return 3;
    }
  }
  return 2;
}
