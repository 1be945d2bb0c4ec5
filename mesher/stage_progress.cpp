#include "mesher/stage_progress.h"

#include <fmt/format.h>

#include <algorithm>
#include <cstdio>

namespace hc {

namespace {
constexpr int kBarWidth = 20;
}

StageProgress::StageProgress(bool quiet, int stages, std::FILE* out) : quiet_(quiet), out_(out), stages_(stages) {
  if (!quiet_) thread_ = std::thread([this] { tick(); });
}

StageProgress::~StageProgress() {
  if (thread_.joinable()) {
    {
      std::lock_guard lock(mu_);
      stop_ = true;
    }
    cv_.notify_all();
    thread_.join();
  }
}

void StageProgress::begin(const std::string& name) {
  std::lock_guard lock(mu_);
  ++index_;
  name_ = name;
  start_ = std::chrono::steady_clock::now();
  fraction_ = -1;
  drawn_ = 0;
  bar_open_ = false;
  running_ = true;
  if (!quiet_) {
    const int digits = static_cast<int>(std::to_string(stages_).size());
    std::fprintf(out_, "[%*d/%d] %-22s", digits, index_, stages_, name.c_str());
    std::fflush(out_);
  }
}

void StageProgress::update(double fraction) { fraction_ = std::clamp(fraction, 0.0, 1.0); }

// Known fraction: "[#####...]" filled as it grows. Unknown: one dot per second.
void StageProgress::draw_locked(bool final) {
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  if (!bar_open_) {
    if (final || secs < 1.0) return;  // short stages get no bar
    bar_open_ = true;
    drawn_ = 0;
    dots_ = fraction_ < 0;
    std::fputc(dots_ ? ' ' : '[', out_);
  }
  if (dots_) {
    for (; drawn_ < static_cast<int>(secs); ++drawn_) std::fputc('.', out_);
  } else {
    const int want = final ? kBarWidth : static_cast<int>(std::max(0.0, fraction_.load()) * kBarWidth);
    for (; drawn_ < want; ++drawn_) std::fputc('#', out_);
    if (final) std::fputc(']', out_);
  }
  std::fflush(out_);
}

void StageProgress::tick() {
  std::unique_lock lock(mu_);
  while (!stop_) {
    cv_.wait_for(lock, std::chrono::milliseconds(100));
    if (running_ && !stop_) draw_locked(false);
  }
}

double StageProgress::end(const std::string& summary) {
  std::lock_guard lock(mu_);
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  if (!quiet_) {
    draw_locked(true);
    std::fprintf(out_, " %8.2f s%s%s\n", secs, summary.empty() ? "" : "  ", summary.c_str());
    for (const std::string& text : held_notes_) std::fprintf(out_, "      note: %s\n", text.c_str());
    std::fflush(out_);
  }
  held_notes_.clear();
  running_ = false;
  return secs;
}

void StageProgress::add_stages(int n) {
  std::lock_guard lock(mu_);
  stages_ += n;
}

void StageProgress::note(const std::string& text) {
  std::lock_guard lock(mu_);
  if (quiet_) return;
  if (running_) {
    held_notes_.push_back(text);
    return;
  }
  std::fprintf(out_, "      note: %s\n", text.c_str());
  std::fflush(out_);
}

std::string thousands(std::size_t n) {
  const std::string digits = std::to_string(n);
  std::string s;
  for (std::size_t i = 0; i < digits.size(); ++i) {
    if (i > 0 && (digits.size() - i) % 3 == 0) s += ',';
    s += digits[i];
  }
  return s;
}

}  // namespace hc
