// Outputs are written atomically: into a temp file beside the target, renamed over it only when
// complete. A failed or interrupted write leaves no half-written file and keeps the old one.
#pragma once

#include <filesystem>
#include <functional>
#include <ostream>
#include <string>

namespace hc {

// Calls write(stream) on a temp file next to path, flushes, checks the stream, then renames it
// to path. On any failure the temp file is removed and an Error (BadInput for an unwritable
// destination, else the thrown error) propagates; path is untouched.
void write_atomically(const std::filesystem::path& path, const std::function<void(std::ostream&)>& write,
                      bool binary = false);

// A file written now and put in place only once the caller decides (an output written while
// the mesh is still being checked): commit() renames it onto its destination; otherwise it is
// removed, by the destructor or, on a signal, by remove_pending_temp_files. It lies beside the
// destination as ".<name>.tmp<pid>-<n>.<name>", so its extension is still the destination's.
class PendingFile {
 public:
  // Throws Error(BadInput) when the destination's folder does not exist.
  explicit PendingFile(const std::filesystem::path& destination);
  ~PendingFile();
  PendingFile(const PendingFile&) = delete;
  PendingFile& operator=(const PendingFile&) = delete;
  const std::filesystem::path& path() const { return temp_; }  // where to write it
  const std::filesystem::path& destination() const { return destination_; }
  void commit();  // throws Error(BadInput) when the rename fails (the file is then removed)

 private:
  std::filesystem::path destination_, temp_;
  int slot_ = -1;
  bool done_ = false;
};

// Temp files still open or pending (for signal handlers to remove on SIGINT/SIGTERM).
void remove_pending_temp_files() noexcept;

}  // namespace hc
