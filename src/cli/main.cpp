// hexconform: STL to conformal hex-dominant mesh. This file only dispatches to subcommands.
#include <malloc.h>

#include <climits>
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
  // The stages allocate and free large arrays over and over. By default glibc hands each back
  // to the system and faults fresh zeroed pages in for the next; kept for reuse instead (up to
  // glibc's 32 MB limit for this setting), the mesh command on pillow_block_prt2 takes 0.1 s of
  // system time instead of 0.3 s and less user time too, at the same peak memory.
  mallopt(M_MMAP_THRESHOLD, 32 * 1024 * 1024);
  mallopt(M_TRIM_THRESHOLD, INT_MAX);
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
