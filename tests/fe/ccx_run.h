// Runs CalculiX (ccx) on a deck in its own folder and reads the .dat it writes.
#pragma once

#include <cctype>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "mesh/vec3.h"

namespace hc::fe_test {

struct CcxRun {
  int exit_code = -1;
  std::string log;                    // ccx's standard output and error
  std::vector<std::string> problems;  // lines naming an error, a warning, a Jacobian or a distorted element
  std::filesystem::path dat;
  bool ok() const { return exit_code == 0 && problems.empty(); }
};

inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Copies nothing: the deck must already be dir/job.inp. One thread (the machine is shared).
inline CcxRun run_ccx(const std::filesystem::path& dir, const std::string& job) {
  CcxRun r;
  const std::string cmd = "cd '" + dir.string() + "' && OMP_NUM_THREADS=1 CCX_NPROC_EQUATION_SOLVER=1 ccx -i " + job +
                          " > " + job + ".log 2>&1";
  const int rc = std::system(cmd.c_str());
  r.exit_code = (rc != -1 && WIFEXITED(rc)) ? WEXITSTATUS(rc) : -1;
  r.log = slurp(dir / (job + ".log"));
  // ccx exits 0 after most *ERRORs, so its output is read: any line naming an error, a warning,
  // a Jacobian (nonpositive / negative) or a distorted element, in any case, is a problem.
  std::istringstream ls(r.log);
  for (std::string line; std::getline(ls, line);) {
    std::string low = line;
    for (char& c : low) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    for (const char* w : {"error", "warning", "jacobian", "distorted"})
      if (low.find(w) != std::string::npos) {
        r.problems.push_back(line);
        break;
      }
  }
  r.dat = dir / (job + ".dat");
  if (!std::filesystem::exists(r.dat)) r.problems.push_back("no .dat written");
  return r;
}

// The rows (node or element number, then values) of every .dat block whose header names this
// quantity ("displacements", "total force", ...) and set, in order.
inline std::vector<std::vector<double>> dat_block(const std::string& dat, const std::string& what,
                                                  const std::string& set) {
  std::vector<std::vector<double>> rows;
  std::istringstream in(dat);
  std::string line;
  std::string set_upper = set;
  for (char& c : set_upper) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  while (std::getline(in, line)) {
    if (line.find(what) == std::string::npos || line.find("for set " + set_upper + " ") == std::string::npos) continue;
    bool started = false;
    while (std::getline(in, line)) {
      std::istringstream ls(line);
      std::vector<double> v;
      double x;
      while (ls >> x) v.push_back(x);
      if (v.empty()) {
        if (started) break;
        continue;
      }
      started = true;
      rows.push_back(v);
    }
  }
  return rows;
}

}  // namespace hc::fe_test
