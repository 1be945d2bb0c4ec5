// Helpers shared by the tests that drive the CLI: a scratch folder per test file, whole-file read.
#pragma once

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace hc::test {

// HC_TEST_TMP/<name>, created on first use.
inline std::filesystem::path scratch_dir(const std::string& name) {
  const std::filesystem::path p = std::filesystem::path(HC_TEST_TMP) / name;
  std::filesystem::create_directories(p);
  return p;
}

inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace hc::test
