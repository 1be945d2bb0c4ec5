// Determinism (same bytes across runs and thread counts), --max-elements refusals, and an
// interrupted run leaving the previous output and no temp file behind.
#include <fcntl.h>
#include <signal.h>
#include <sys/inotify.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "util/atomic_file.h"
#include "util/error.h"

namespace fs = std::filesystem;

#include "cli_test_util.h"

namespace {

const fs::path& tmp_dir() {
  static const fs::path d = hc::test::scratch_dir("robustness");
  return d;
}

using hc::test::slurp;

// tmp_dir() / name, empty.
fs::path empty_dir(const std::string& name) {
  const fs::path d = tmp_dir() / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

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

// A write that cannot be put in place is the user's to mend (exit code 2), named by its file, as
// PendingFile::commit says it; nothing is left behind. (A run whose check replaces the mesh
// writes afresh this way: it exited 3 with the library's own message before.)
TEST(WriteAtomically, ADestinationThatIsAFolderIsBadInputAndLeavesNothing) {
  const fs::path d = empty_dir("atomic_folder");
  fs::create_directories(d / "out.vtu" / "inside");
  try {
    hc::write_atomically(d / "out.vtu", [](std::ostream& os) { os << "new\n"; });
    ADD_FAILURE() << "no error";
  } catch (const hc::Error& e) {
    EXPECT_EQ(e.kind(), hc::ErrorKind::BadInput);
    EXPECT_NE(std::string(e.what()).find("cannot put the written file in place"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find((d / "out.vtu").string()), std::string::npos) << e.what();
  }
  std::size_t entries = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(d)) ++entries;
  EXPECT_EQ(entries, 1u);  // the folder alone
}

TEST(PendingFile, InPlaceOnlyWhenCommittedElseRemoved) {
  const fs::path d = empty_dir("pending");
  const fs::path out = d / "out.vtu";
  std::ofstream(out) << "old\n";
  const auto write = [](const fs::path& p, const char* text) { hc::write_atomically(p, [&](std::ostream& os) { os << text; }); };
  {
    hc::PendingFile dropped(out);
    EXPECT_EQ(dropped.path().extension(), ".vtu");  // writers choose the format by it
    EXPECT_EQ(dropped.path().parent_path(), d);
    write(dropped.path(), "dropped\n");
    EXPECT_EQ(slurp(out), "old\n");
  }
  EXPECT_EQ(slurp(out), "old\n");
  {
    hc::PendingFile kept(out);
    write(kept.path(), "new\n");
    kept.commit();
  }
  EXPECT_EQ(slurp(out), "new\n");
  {
    hc::PendingFile interrupted(out);
    write(interrupted.path(), "interrupted\n");
    hc::remove_pending_temp_files();  // what the signal handler does
    EXPECT_FALSE(fs::exists(interrupted.path()));
  }
  std::size_t files = 0;
  for (const auto& e : fs::directory_iterator(d)) {
    ++files;
    EXPECT_EQ(e.path(), out) << "left behind";
  }
  EXPECT_EQ(files, 1u);
  EXPECT_THROW(hc::PendingFile(d / "no_such_folder" / "out.vtu"), hc::Error);
}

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

// The outputs are written alongside the check into pending files: an output that cannot be put
// in place fails the run with exit code 2 naming it, the other outputs stay as they were, and no
// pending file is left behind.
TEST(Outputs, AnOutputThatCannotBePutInPlaceFailsTheRunAndLeavesNothing) {
  const fs::path d = empty_dir("unplaceable");
  fs::create_directories(d / "out.msh" / "inside");  // a folder where a file should go
  const fs::path vtu = d / "out.vtu";
  std::ofstream(vtu) << "old\n";
  const CliRun r = run_cli("mesh " + kSample + " " + kCoarse + " -q -o '" + (d / "out.msh").string() + "' -o '" + vtu.string() + "'",
                           "unplaceable");
  EXPECT_EQ(r.rc, 2) << r.err;
  EXPECT_NE(r.err.find((d / "out.msh").string() + ": cannot put the written file in place: Is a directory"), std::string::npos) << r.err;
  EXPECT_EQ(slurp(vtu), "old\n");
  for (const auto& e : fs::directory_iterator(d))
    EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << "left behind: " << e.path();
  const CliRun missing = run_cli("mesh " + kSample + " " + kCoarse + " -q -o '" + (d / "no_such" / "out.vtu").string() + "'",
                                 "unplaceable_missing");
  EXPECT_EQ(missing.rc, 2) << missing.err;
  EXPECT_NE(missing.err.find("output folder does not exist"), std::string::npos) << missing.err;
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
  const fs::path d = empty_dir(tag);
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
  const fs::path d = empty_dir("sig_write");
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

bool has_temp_file(const fs::path& d) {
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(d, ec))
    if (e.path().filename().string().find(".tmp") != std::string::npos) return true;
  return false;
}

// Runs `hexconform mesh femur.stl -o out.inp -o out.vtu -o out.msh` with its progress on a pipe
// and sends sig as soon as fire(progress so far, folder) holds. The earlier outputs must stay
// byte-identical and no temp file may remain.
void interrupt_when(int sig, const std::string& tag,
                    const std::function<bool(const std::string&, const fs::path&)>& fire) {
  const fs::path d = empty_dir(tag);
  const std::vector<std::string> names = {"out.inp", "out.vtu", "out.msh"};
  for (const auto& n : names) std::ofstream(d / n) << "previous " << n << "\n";
  const std::string sample = std::string(HC_SAMPLES) + "/femur.stl";
  int fd[2];
  ASSERT_EQ(pipe(fd), 0);
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    close(fd[0]);
    dup2(fd[1], 2);
    freopen("/dev/null", "w", stdout);
    const std::string a = (d / names[0]).string(), b = (d / names[1]).string(), c = (d / names[2]).string();
    execl(HC_EXE, HC_EXE, "mesh", sample.c_str(), "-o", a.c_str(), "-o", b.c_str(), "-o", c.c_str(),
          static_cast<char*>(nullptr));
    _exit(127);
  }
  close(fd[1]);
  fcntl(fd[0], F_SETFL, O_NONBLOCK);
  std::string progress;
  bool fired = false;
  int st = 0;
  for (;;) {
    char buf[4096];
    const ssize_t n = read(fd[0], buf, sizeof buf);
    if (n > 0) progress.append(buf, std::size_t(n));
    if (fire(progress, d)) {
      kill(pid, sig);
      fired = true;
      break;
    }
    if (waitpid(pid, &st, WNOHANG) == pid) break;  // ended before the moment came
    std::this_thread::sleep_for(std::chrono::microseconds(200));
  }
  if (fired) waitpid(pid, &st, 0);
  close(fd[0]);
  ASSERT_TRUE(fired) << "the run ended (status " << st << ") before the moment to interrupt it:\n" << progress;
  EXPECT_TRUE(WIFSIGNALED(st) && WTERMSIG(st) == sig) << "status " << st << "\n" << progress;
  for (const auto& n : names) EXPECT_EQ(slurp(d / n), "previous " + n + "\n") << n;
  for (const auto& e : fs::directory_iterator(d))
    EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << "left behind: " << e.path();
}

// The stage banner "[6/10] convert" is printed when the stage starts.
TEST(Interrupt, SigintDuringConversion) {
  interrupt_when(SIGINT, "sigint_convert",
                 [](const std::string& p, const fs::path&) { return p.find("] convert") != std::string::npos; });
}

// Once a temp output exists the run is writing (the meshes alongside the check, the deck after
// it): the signal lands mid-write, or between writing a pending output and putting it in place.
TEST(Interrupt, SigtermDuringWrite) {
  interrupt_when(SIGTERM, "sigterm_write", [](const std::string& p, const fs::path& d) {
    return p.find("] check") != std::string::npos && has_temp_file(d);
  });
}

// Each output path is replaced exactly once, by its final file: no intermediate version (such as
// a mesh-only .inp before the full deck) is ever in place, so no interrupt can leave one behind.
TEST(Interrupt, EachOutputReplacedOnce) {
  const fs::path d = empty_dir("replaced_once");
  const int ino = inotify_init1(IN_NONBLOCK);
  ASSERT_GE(ino, 0);
  ASSERT_GE(inotify_add_watch(ino, d.c_str(), IN_MOVED_TO | IN_CLOSE_WRITE), 0);
  const CliRun r = run_cli("mesh " + kSample + " " + kCoarse + " -q -o '" + (d / "out.inp").string() + "' -o '" +
                               (d / "out.vtu").string() + "'",
                           "replaced_once");
  ASSERT_EQ(r.rc, 0) << r.err;
  std::map<std::string, int> moved, written;
  alignas(inotify_event) char buf[1 << 16];
  for (ssize_t n; (n = read(ino, buf, sizeof buf)) > 0;)
    for (char* p = buf; p < buf + n;) {
      const auto* e = reinterpret_cast<const inotify_event*>(p);
      if (e->len) ++((e->mask & IN_MOVED_TO) ? moved : written)[e->name];
      p += sizeof(inotify_event) + e->len;
    }
  close(ino);
  EXPECT_EQ(moved["out.inp"], 1);
  EXPECT_EQ(moved["out.vtu"], 1);
  EXPECT_EQ(written["out.inp"], 0) << "written in place instead of renamed";
  EXPECT_EQ(written["out.vtu"], 0) << "written in place instead of renamed";
}

}  // namespace
