// Determinism (same bytes across runs and thread counts), --max-elements refusals, and an
// interrupted run leaving the previous output and no temp file behind.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>

#include <gtest/gtest.h>

#include "util/atomic_file.h"

namespace fs = std::filesystem;

#include "cli_test_util.h"

namespace {

const fs::path& tmp_dir() {
  static const fs::path d = hc::test::scratch_dir("robustness");
  return d;
}

using hc::test::slurp;

struct CliRun {
  int rc = -1;
  std::string err;
  double seconds = 0;
};

CliRun run_cli(const std::string& args, const std::string& tag) {
  const fs::path log = tmp_dir() / (tag + ".log");
  const std::string cmd = std::string("'") + HC_EXE + "' " + args + " > /dev/null 2> '" + log.string() + "'";
  const auto t0 = std::chrono::steady_clock::now();
  const int st = std::system(cmd.c_str());
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return {WIFEXITED(st) ? WEXITSTATUS(st) : -1, slurp(log), s};
}

const std::string kSample = std::string(HC_SAMPLES) + "/coupling.stl";  // volume 0.19
const std::string kCoarse = "--size 0.09";                                 // about 3,000 elements

TEST(Determinism, MeshSameBytesAcrossRunsAndThreadCounts) {
  const fs::path d = tmp_dir() / "det_mesh";
  fs::create_directories(d);
  std::string first;
  int k = 0;
  for (int threads : {1, 2, 1}) {
    const fs::path out = d / ("run" + std::to_string(k) + ".inp");
    const CliRun r = run_cli("mesh " + kSample + " " + kCoarse + " -q --threads " + std::to_string(threads) + " -o '" +
                              out.string() + "' -o '" + (d / ("run" + std::to_string(k) + ".msh")).string() + "'",
                          "det_mesh" + std::to_string(k));
    ASSERT_EQ(r.rc, 0) << r.err;
    const std::string bytes = slurp(out) + slurp(d / ("run" + std::to_string(k) + ".msh"));
    ASSERT_GT(bytes.size(), 1000u);
    if (k == 0)
      first = bytes;
    else
      EXPECT_TRUE(bytes == first) << "run " << k << " (--threads " << threads << ") differs from run 0 (--threads 1)";
    ++k;
  }
}

TEST(Determinism, ConvertSameBytesAcrossThreadCounts) {
  const fs::path d = tmp_dir() / "det_convert";
  fs::create_directories(d);
  const fs::path hexdom = d / "hexdom.msh";
  CliRun r = run_cli("mesh " + kSample + " " + kCoarse + " -q --stop-after hexdom -o '" + hexdom.string() + "'",
                  "det_hexdom");
  ASSERT_EQ(r.rc, 0) << r.err;
  std::string first;
  for (int threads : {1, 2}) {
    const fs::path out = d / ("conv" + std::to_string(threads) + ".vtu");
    r = run_cli("convert '" + hexdom.string() + "' -q --threads " + std::to_string(threads) + " -o '" + out.string() + "'",
                "det_convert" + std::to_string(threads));
    ASSERT_EQ(r.rc, 0) << r.err;
    if (threads == 1)
      first = slurp(out);
    else
      EXPECT_TRUE(slurp(out) == first) << "convert --threads 2 differs from --threads 1";
  }
}

TEST(Limits, MeshMaxElementsRefusesBeforeMeshing) {
  const fs::path d = tmp_dir() / "max_mesh";
  fs::create_directories(d);
  const fs::path out = d / "out.inp";
  std::ofstream(out) << "old\n";
  // Size 0.01 on coupling: about 2.3 million elements predicted.
  const CliRun r = run_cli("mesh " + kSample + " --size 0.01 --max-elements 50000 -o '" + out.string() + "'", "max_mesh");
  EXPECT_EQ(r.rc, 2) << r.err;
  EXPECT_NE(r.err.find("--max-elements 50000"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("coupling.stl"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("--size"), std::string::npos) << "the hint names a size that fits: " << r.err;
  EXPECT_LT(r.seconds, 5.0) << "refused only after " << r.seconds << " s";
  EXPECT_EQ(slurp(out), "old\n");
  // Within the limit it runs.
  const CliRun ok = run_cli("mesh " + kSample + " " + kCoarse + " -q --max-elements 50000 -o '" + out.string() + "'",
                         "max_mesh_ok");
  EXPECT_EQ(ok.rc, 0) << ok.err;
}

TEST(Limits, ConvertMaxElementsRefuses) {
  const fs::path d = tmp_dir() / "max_convert";
  fs::create_directories(d);
  const fs::path in = d / "two_hexes.msh", out = d / "out.inp";
  std::ofstream(in) << "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n12\n"
                       "1 0 0 0\n2 1 0 0\n3 1 1 0\n4 0 1 0\n5 0 0 1\n6 1 0 1\n7 1 1 1\n8 0 1 1\n"
                       "9 2 0 0\n10 2 1 0\n11 2 0 1\n12 2 1 1\n$EndNodes\n$Elements\n2\n"
                       "1 5 2 1 1 1 2 3 4 5 6 7 8\n2 5 2 1 1 2 9 10 3 6 11 12 7\n$EndElements\n";
  std::ofstream(out) << "old\n";
  CliRun r = run_cli("convert '" + in.string() + "' -q --max-elements 15 -o '" + out.string() + "'", "max_convert");
  EXPECT_EQ(r.rc, 2) << r.err;
  EXPECT_NE(r.err.find("--max-elements 15"), std::string::npos) << r.err;
  EXPECT_EQ(slurp(out), "old\n");
  r = run_cli("convert '" + in.string() + "' -q --max-elements 16 -o '" + out.string() + "'", "max_convert_ok");
  EXPECT_EQ(r.rc, 0) << r.err;
}

// SIGINT or SIGTERM during a run: the earlier output stays byte-identical, no temp file remains.
void interrupt_test(int sig, const std::string& tag) {
  const fs::path d = tmp_dir() / tag;
  fs::remove_all(d);
  fs::create_directories(d);
  const fs::path out = d / "out.inp";
  const std::string old = "** previous result\n";
  std::ofstream(out) << old;
  const std::string sample = std::string(HC_SAMPLES) + "/femur.stl";
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    const std::string o = out.string();
    freopen("/dev/null", "w", stderr);
    execl(HC_EXE, HC_EXE, "mesh", sample.c_str(), "-q", "-o", o.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  kill(pid, sig);
  int st = 0;
  waitpid(pid, &st, 0);
  EXPECT_TRUE(WIFSIGNALED(st) && WTERMSIG(st) == sig) << "the run ended before the signal, status " << st;
  EXPECT_EQ(slurp(out), old);
  for (const auto& e : fs::directory_iterator(d))
    EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << "left behind: " << e.path();
}

// The signal arriving in the middle of writing the output (the window the run above rarely hits):
// the same handler as main.cpp's removes the half-written temp file.
extern "C" void remove_and_reraise(int sig) {
  hc::remove_pending_temp_files();
  signal(sig, SIG_DFL);
  raise(sig);
}

TEST(Interrupt, SignalDuringWriteRemovesTempFile) {
  const fs::path d = tmp_dir() / "sig_write";
  fs::remove_all(d);
  fs::create_directories(d);
  const fs::path out = d / "out.inp";
  std::ofstream(out) << "old\n";
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    signal(SIGINT, remove_and_reraise);
    hc::write_atomically(out, [](std::ostream& os) {
      os << std::string(1 << 20, 'x');
      os.flush();
      raise(SIGINT);
    });
    _exit(0);
  }
  int st = 0;
  waitpid(pid, &st, 0);
  EXPECT_TRUE(WIFSIGNALED(st) && WTERMSIG(st) == SIGINT) << st;
  EXPECT_EQ(slurp(out), "old\n");
  for (const auto& e : fs::directory_iterator(d)) EXPECT_EQ(e.path().filename(), "out.inp") << "left behind: " << e.path();
}

TEST(Interrupt, SigintLeavesPreviousOutput) { interrupt_test(SIGINT, "sigint"); }
TEST(Interrupt, SigtermLeavesPreviousOutput) { interrupt_test(SIGTERM, "sigterm"); }

}  // namespace
