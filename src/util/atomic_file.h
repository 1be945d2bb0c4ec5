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

// Temp files still open (for signal handlers to remove on SIGINT/SIGTERM).
void remove_pending_temp_files() noexcept;

}  // namespace hc
