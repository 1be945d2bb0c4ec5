// Console progress for the pipeline's named stages: "[3/6] tetrahedralize", a bar that appears
// once a stage has run for a second (appended to the line, so it reads the same in a terminal
// and in a log file), and the stage's time and summary at its end. Output goes to stderr (or
// the given stream).
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdio>
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace hc {

class StageProgress {
 public:
  explicit StageProgress(bool quiet, int stages, std::FILE* out = stderr);
  ~StageProgress();
  StageProgress(const StageProgress&) = delete;
  StageProgress& operator=(const StageProgress&) = delete;

  void begin(const std::string& name);
  // Fraction done in [0,1]; negative when the stage cannot tell (then dots mark the time).
  void update(double fraction);
  // Ends the current stage, printing its time and summary; returns its time in seconds.
  double end(const std::string& summary = {});
  // More stages than announced (a retry).
  void add_stages(int n);
  // A line of its own ("      note: ..."); one given while a stage runs waits for the stage's
  // line to end, so that it does not split that line.
  void note(const std::string& text);

 private:
  void tick();  // background thread: draws the bar
  void draw_locked(bool final);

  bool quiet_;
  std::FILE* out_;
  int stages_, index_ = 0;
  std::vector<std::string> held_notes_;
  std::string name_;
  std::chrono::steady_clock::time_point start_;
  std::atomic<double> fraction_{-1};
  int drawn_ = 0;       // bar characters (or dots) printed so far
  bool bar_open_ = false, dots_ = false, running_ = false, stop_ = false;
  std::mutex mu_;
  std::condition_variable cv_;
  std::thread thread_;
};

// 1234567 -> "1,234,567", as counts read on the console.
std::string thousands(std::size_t n);

}  // namespace hc
