#include "io/text_reader.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <fstream>
#include <system_error>

#include <fmt/format.h>

#include "util/error.h"

namespace hc::io {

std::string load_file(const std::filesystem::path& p) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const std::string name = p.string();
  if (!fs::exists(p, ec)) throw_bad_input(name, -1, "file not found", "check the path");
  if (fs::is_directory(p, ec)) throw_bad_input(name, -1, "is a folder, not a file");
  std::ifstream in(p, std::ios::binary);
  if (!in) throw_bad_input(name, -1, "cannot open for reading", "check permissions");
  std::string data;
  in.seekg(0, std::ios::end);
  const auto size = in.tellg();
  if (size < 0) throw_bad_input(name, -1, "cannot read the file size");
  data.resize(static_cast<std::size_t>(size));
  in.seekg(0);
  if (size > 0 && !in.read(data.data(), size)) throw_bad_input(name, -1, "read error");
  if (data.empty()) throw_bad_input(name, -1, "empty file");
  return data;
}

static bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\f' || c == '\v'; }

bool TextReader::at_end() {
  while (pos_ < d_.size()) {
    const char c = d_[pos_];
    if (c == '\n') {
      ++line_;
      ++pos_;
    } else if (is_space(c)) {
      ++pos_;
    } else if (comment_ && c == comment_) {
      while (pos_ < d_.size() && d_[pos_] != '\n') ++pos_;
    } else {
      return false;
    }
  }
  return true;
}

std::string_view TextReader::token(const char* what) {
  if (at_end()) fail(fmt::format("unexpected end of file, expected {}", what), "the file is truncated");
  const std::size_t b = pos_;
  while (pos_ < d_.size() && !is_space(d_[pos_])) ++pos_;
  return d_.substr(b, pos_ - b);
}

std::string_view TextReader::peek() {
  if (at_end()) return {};
  std::size_t e = pos_;
  while (e < d_.size() && !is_space(d_[e])) ++e;
  return d_.substr(pos_, e - pos_);
}

std::int64_t TextReader::integer(const char* what) {
  const auto t = token(what);
  std::int64_t v = 0;
  if (!parse_int(t, v)) fail(fmt::format("expected {} (an integer), found '{}'", what, show(t)));
  return v;
}

double TextReader::real(const char* what) {
  const auto t = token(what);
  double v = 0;
  if (!parse_real(t, v)) fail(fmt::format("expected {} (a number), found '{}'", what, show(t)));
  if (!std::isfinite(v)) fail(fmt::format("{} is not finite: '{}'", what, show(t)), "NaN or infinite coordinates");
  return v;
}

std::size_t TextReader::count(const char* what, std::size_t min_bytes_each) {
  const std::int64_t n = integer(what);
  if (n < 0) fail(fmt::format("{} is negative ({})", what, n));
  if (static_cast<std::uint64_t>(n) > (d_.size() - pos_) / std::max<std::size_t>(min_bytes_each, 1) + 1)
    fail(fmt::format("{} = {} is more than the rest of the file can hold", what, n), "the file is truncated or garbled");
  return static_cast<std::size_t>(n);
}

std::string_view TextReader::rest_of_line() {
  const std::size_t b = pos_;
  while (pos_ < d_.size() && d_[pos_] != '\n') ++pos_;
  std::size_t e = pos_;
  if (pos_ < d_.size()) {
    ++pos_;
    ++line_;
  }
  while (e > b && d_[e - 1] == '\r') --e;
  return d_.substr(b, e - b);
}

bool TextReader::line_empty() {
  while (pos_ < d_.size() && d_[pos_] != '\n' && is_space(d_[pos_])) ++pos_;
  return pos_ >= d_.size() || d_[pos_] == '\n';
}

void TextReader::fail(const std::string& what, const std::string& hint) const {
  throw Error(ErrorKind::BadInput, what, Location{file_, line_, -1}, hint);
}

bool parse_int(std::string_view s, std::int64_t& v) {
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  if (s.empty()) return false;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  return r.ec == std::errc() && r.ptr == s.data() + s.size();
}

bool parse_real(std::string_view s, double& v) {
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  if (s.empty()) return false;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  return r.ec == std::errc() && r.ptr == s.data() + s.size();
}

std::string lower(std::string_view s) {
  std::string r(s);
  for (auto& c : r) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return r;
}

std::string show(std::string_view s) {
  std::string r;
  for (std::size_t i = 0; i < s.size() && i < 40; ++i) {
    const auto c = static_cast<unsigned char>(s[i]);
    if (c >= 32 && c < 127) r += static_cast<char>(c);
    else r += fmt::format("\\x{:02x}", c);
  }
  if (s.size() > 40) r += "...";
  return r;
}

}  // namespace hc::io
