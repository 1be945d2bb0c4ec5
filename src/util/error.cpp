#include "util/error.h"

namespace hc {

std::string Location::to_string() const {
  std::string s;
  if (!file.empty()) s += file;
  if (line >= 0) s += (s.empty() ? "line " : ":") + std::to_string(line);
  if (element >= 0) s += (s.empty() ? "" : ": ") + std::string("element ") + std::to_string(element);
  return s;
}

static std::string compose(const Location& where, const std::string& what, const std::string& hint) {
  std::string s = where.to_string();
  if (!s.empty()) s += ": ";
  s += what;
  if (!hint.empty()) s += " (" + hint + ")";
  return s;
}

// A bad input file always says what to do, even where the reader had nothing more specific.
static std::string hint_or_default(ErrorKind kind, const Location& where, std::string hint) {
  if (!hint.empty() || kind != ErrorKind::BadInput || where.file.empty()) return hint;
  return where.line >= 0 ? "correct that line, or export the file again from its source"
                         : "check that this is the file you meant, or export it again from its source";
}

Error::Error(ErrorKind kind, std::string what, Location where, std::string hint)
    : std::runtime_error(compose(where, what, hint_or_default(kind, where, hint))),
      kind_(kind),
      where_(std::move(where)),
      problem_(std::move(what)),
      hint_(hint_or_default(kind, where_, std::move(hint))) {}

void throw_bad_input(const std::string& file, std::int64_t line, const std::string& what,
                     const std::string& hint) {
  throw Error(ErrorKind::BadInput, what, Location{file, line, -1}, hint);
}

}  // namespace hc
