// Each subcommand registers itself on the CLI11 app and returns the function that runs it.
// The CLI only parses arguments and calls the library; exit codes follow util/error.h.
#pragma once

#include <CLI/CLI.hpp>
#include <functional>
#include <string>
#include <vector>

namespace hc::cli {

struct Command {
  CLI::App* app = nullptr;
  std::function<int()> run;  // returns the exit code; may throw hc::Error
};

// Registration functions, one per subcommand file (cmd_<name>.cpp).
using Registrar = Command (*)(CLI::App&);
std::vector<Registrar>& registrars();

// Registers at static-initialisation time: `static const bool r = hc::cli::add(&register_x);`
inline bool add(Registrar r) {
  registrars().push_back(r);
  return true;
}

}  // namespace hc::cli
