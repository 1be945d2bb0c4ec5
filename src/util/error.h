// Errors carry what is wrong, where, and what to do; the CLI maps the kind to the exit code.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>

namespace hc {

// The CLI contract: 0 ok, 1 result fails validation, 2 bad input or usage, 3 internal error.
enum class ErrorKind : int { Validation = 1, BadInput = 2, Internal = 3 };

inline int exit_code(ErrorKind k) { return static_cast<int>(k); }

// Where a problem is: any of file, line (1-based), element id (0-based global) may be unset.
struct Location {
  std::string file;
  std::int64_t line = -1;
  std::int64_t element = -1;
  std::string to_string() const;  // "file.stl:12: element 7: " or "" when nothing is set
};

class Error : public std::runtime_error {
 public:
  // what() is the full one-line message: "<where>: <what>[ (<hint>)]".
  Error(ErrorKind kind, std::string what, Location where = {}, std::string hint = {});
  ErrorKind kind() const { return kind_; }
  const Location& where() const { return where_; }
  const std::string& problem() const { return problem_; }
  const std::string& hint() const { return hint_; }

 private:
  ErrorKind kind_;
  Location where_;
  std::string problem_;
  std::string hint_;
};

// Shorthand for the most common case: bad input at file:line.
[[noreturn]] void throw_bad_input(const std::string& file, std::int64_t line, const std::string& what,
                                  const std::string& hint = {});

}  // namespace hc
