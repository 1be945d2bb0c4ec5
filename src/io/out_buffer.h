// A growing text buffer flushed to the stream in large chunks: writers format numbers with fmt
// into it instead of iostream << per number (1M elements in about a second). Internal to src/io.
#pragma once

#include <iterator>
#include <ostream>

#include <fmt/format.h>

namespace hc::io {

class OutBuffer {
 public:
  explicit OutBuffer(std::ostream& os) : os_(os) {}
  ~OutBuffer() { flush(); }
  OutBuffer(const OutBuffer&) = delete;
  OutBuffer& operator=(const OutBuffer&) = delete;

  template <class... T>
  void print(fmt::format_string<T...> f, T&&... args) {
    fmt::format_to(std::back_inserter(buf_), f, std::forward<T>(args)...);
    if (buf_.size() > (1u << 20)) flush();
  }
  void put(char c) { buf_.push_back(c); }
  void write(const char* p, std::size_t n) {
    buf_.append(p, p + n);
    if (buf_.size() > (1u << 20)) flush();
  }
  void flush() {
    if (buf_.size()) os_.write(buf_.data(), static_cast<std::streamsize>(buf_.size()));
    buf_.clear();
  }

 private:
  std::ostream& os_;
  fmt::memory_buffer buf_;
};

}  // namespace hc::io
