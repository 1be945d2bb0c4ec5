#include "util/atomic_file.h"

#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <fstream>
#include <mutex>
#include <set>

#include "util/error.h"

namespace hc {

namespace {
std::mutex g_mutex;
std::set<std::string>& pending() {
  static std::set<std::string> s;
  return s;
}
}  // namespace

void remove_pending_temp_files() noexcept {
  // Called from signal handlers: no locking, best effort unlink.
  for (const auto& p : pending()) ::unlink(p.c_str());
}

void write_atomically(const std::filesystem::path& path, const std::function<void(std::ostream&)>& write,
                      bool binary) {
  namespace fs = std::filesystem;
  const fs::path dir = path.has_parent_path() ? path.parent_path() : fs::path(".");
  std::error_code ec;
  if (!fs::is_directory(dir, ec))
    throw Error(ErrorKind::BadInput, "output folder does not exist", Location{path.string()},
                "create " + dir.string() + " first");
  const fs::path tmp = dir / ("." + path.filename().string() + ".tmp" + std::to_string(::getpid()));
  {
    std::lock_guard lock(g_mutex);
    pending().insert(tmp.string());
  }
  auto forget = [&] {
    std::lock_guard lock(g_mutex);
    pending().erase(tmp.string());
  };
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
    fs::rename(tmp, path);
  } catch (...) {
    fs::remove(tmp, ec);
    forget();
    throw;
  }
  forget();
}

}  // namespace hc
