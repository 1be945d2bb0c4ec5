// A bounds-checked tokenizer over a whole file held in memory, shared by the text readers.
// Tracks the 1-based line number so every error names file and line. Internal to src/io.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

namespace hc::io {

// The whole file as bytes; throws BadInput when it is missing, unreadable, a folder or empty.
std::string load_file(const std::filesystem::path& p);

class TextReader {
 public:
  TextReader(std::string_view data, std::string file_name, std::int64_t first_line = 1)
      : d_(data), file_(std::move(file_name)), line_(first_line) {}

  // Skips whitespace (and comment lines starting with comment_char when set); true at the end.
  bool at_end();
  // Next whitespace-separated token; throws "unexpected end of file, expected <what>" at the end.
  std::string_view token(const char* what);
  // Next token without consuming it ("" at the end).
  std::string_view peek();
  std::int64_t integer(const char* what);
  double real(const char* what);  // finite only
  // A count of entries that follow, each at least min_bytes_each long: refuses negative counts
  // and counts the rest of the file cannot hold (no huge allocations from garbled headers).
  std::size_t count(const char* what, std::size_t min_bytes_each);
  // The rest of the current line (without the newline), consumed with it.
  std::string_view rest_of_line();
  // Skips to the start of the next line.
  void skip_line() { rest_of_line(); }
  // Skips whitespace on the current line only; true when the line has no more tokens.
  bool line_empty();

  std::int64_t line() const { return line_; }
  const std::string& file() const { return file_; }
  std::size_t offset() const { return pos_; }
  std::string_view data() const { return d_; }
  void set_comment_char(char c) { comment_ = c; }
  [[noreturn]] void fail(const std::string& what, const std::string& hint = {}) const;

 private:
  std::string_view d_;
  std::string file_;
  std::size_t pos_ = 0;
  std::int64_t line_;
  char comment_ = 0;
};

// Number parsing for a token; false when the whole token is not a number of that kind.
bool parse_int(std::string_view s, std::int64_t& v);
bool parse_real(std::string_view s, double& v);
// Lower-case copy, for case-insensitive keywords.
std::string lower(std::string_view s);
// A token shown in an error message: cut short and with unprintable bytes escaped.
std::string show(std::string_view s);

}  // namespace hc::io
