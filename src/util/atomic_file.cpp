#include "util/atomic_file.h"

#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <mutex>
#include <string>

#include "util/error.h"

namespace hc {

namespace {
// The temp files being written, in fixed slots so that a signal handler can walk them without
// locking or allocating (async-signal-safe): a slot's path is valid while its flag is set.
constexpr int kSlots = 64;
struct Slot {
  std::atomic<bool> used{false};
  char path[4096];
};
Slot g_slots[kSlots];
std::mutex g_claim;

int claim_slot(const std::string& p) {
  std::lock_guard lock(g_claim);
  if (p.size() >= sizeof(Slot::path)) return -1;
  for (int i = 0; i < kSlots; ++i)
    if (!g_slots[i].used.load(std::memory_order_relaxed)) {
      std::memcpy(g_slots[i].path, p.c_str(), p.size() + 1);
      g_slots[i].used.store(true, std::memory_order_release);
      return i;
    }
  return -1;  // more concurrent writes than slots: that file is just not cleaned on a signal
}
}  // namespace

void remove_pending_temp_files() noexcept {
  for (auto& s : g_slots)
    if (s.used.load(std::memory_order_acquire)) ::unlink(s.path);
}

namespace {
// The folder a new file for path goes into; it must exist.
std::filesystem::path existing_folder(const std::filesystem::path& path) {
  namespace fs = std::filesystem;
  const fs::path dir = path.has_parent_path() ? path.parent_path() : fs::path(".");
  std::error_code ec;
  if (!fs::is_directory(dir, ec))
    throw Error(ErrorKind::BadInput, "output folder does not exist", Location{path.string()},
                "create " + dir.string() + " first");
  return dir;
}

void release_slot(int slot) {
  if (slot >= 0) g_slots[slot].used.store(false, std::memory_order_release);
}

std::atomic<unsigned> g_pending_count{0};  // tells apart pending files for the same destination

Error cannot_put_in_place(const std::filesystem::path& destination, const std::error_code& ec) {
  return Error(ErrorKind::BadInput, "cannot put the written file in place: " + ec.message(), Location{destination.string()},
               "check that it is not a folder and that its folder is writable");
}
}  // namespace

PendingFile::PendingFile(const std::filesystem::path& destination)
    : destination_(destination),
      temp_(existing_folder(destination) / ("." + destination.filename().string() + ".tmp" + std::to_string(::getpid()) + "-" +
                                            std::to_string(g_pending_count.fetch_add(1)) + "." + destination.filename().string())),
      slot_(claim_slot(temp_.string())) {}

PendingFile::~PendingFile() {
  if (!done_) {
    std::error_code ec;
    std::filesystem::remove(temp_, ec);
  }
  release_slot(slot_);
}

void PendingFile::commit() {
  std::error_code ec;
  std::filesystem::rename(temp_, destination_, ec);
  if (ec) {
    const Error e = cannot_put_in_place(destination_, ec);
    std::filesystem::remove(temp_, ec);
    done_ = true;
    throw e;
  }
  done_ = true;
}

void write_atomically(const std::filesystem::path& path, const std::function<void(std::ostream&)>& write,
                      bool binary) {
  namespace fs = std::filesystem;
  const fs::path dir = existing_folder(path);
  std::error_code ec;
  const fs::path tmp = dir / ("." + path.filename().string() + ".tmp" + std::to_string(::getpid()));
  const int slot = claim_slot(tmp.string());
  auto forget = [&] { release_slot(slot); };
  try {
    std::ofstream out(tmp, binary ? std::ios::binary | std::ios::out : std::ios::out);
    if (!out)
      throw Error(ErrorKind::BadInput, "cannot open for writing", Location{path.string()},
                  "check permissions and free space");
    write(out);
    out.flush();
    if (!out)
      throw Error(ErrorKind::BadInput, "write failed", Location{path.string()}, "check free space");
    out.close();
    fs::rename(tmp, path, ec);
    if (ec) throw cannot_put_in_place(path, ec);  // as PendingFile::commit (a run that writes afresh after its check)
  } catch (...) {
    fs::remove(tmp, ec);
    forget();
    throw;
  }
  forget();
}

}  // namespace hc
