#include "png_write.h"

#include <zlib.h>

#include <cstring>
#include <string>

#include "util/atomic_file.h"
#include "util/error.h"

namespace hc {

namespace {
void put_u32(std::vector<std::uint8_t>& out, std::uint32_t v) {
  for (int s = 24; s >= 0; s -= 8) out.push_back(static_cast<std::uint8_t>(v >> s));
}

// One chunk: length, type, data, CRC over type and data.
void put_chunk(std::vector<std::uint8_t>& out, const char type[5], const std::uint8_t* data, std::size_t n) {
  put_u32(out, static_cast<std::uint32_t>(n));
  const std::size_t start = out.size();
  out.insert(out.end(), type, type + 4);
  out.insert(out.end(), data, data + n);
  const uLong crc = crc32(0L, out.data() + start, static_cast<uInt>(n + 4));
  put_u32(out, static_cast<std::uint32_t>(crc));
}
}  // namespace

std::vector<std::uint8_t> encode_png(const RgbImage& img) {
  if (img.width <= 0 || img.height <= 0 || img.rgb.size() != std::size_t(img.width) * img.height * 3)
    throw Error(ErrorKind::Internal, "encode_png: image size and pixel buffer disagree");
  // Each scanline starts with its filter byte; filter 0 (none) keeps the encoder trivial and
  // deflate still compresses flat backgrounds well.
  const std::size_t row = std::size_t(img.width) * 3;
  std::vector<std::uint8_t> raw((row + 1) * img.height);
  for (int y = 0; y < img.height; ++y) {
    raw[y * (row + 1)] = 0;
    std::memcpy(&raw[y * (row + 1) + 1], img.rgb.data() + y * row, row);
  }
  uLongf zlen = compressBound(static_cast<uLong>(raw.size()));
  std::vector<std::uint8_t> z(zlen);
  if (compress2(z.data(), &zlen, raw.data(), static_cast<uLong>(raw.size()), 6) != Z_OK)
    throw Error(ErrorKind::Internal, "encode_png: zlib compression failed");
  z.resize(zlen);

  std::vector<std::uint8_t> out = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  std::vector<std::uint8_t> ihdr;
  put_u32(ihdr, static_cast<std::uint32_t>(img.width));
  put_u32(ihdr, static_cast<std::uint32_t>(img.height));
  ihdr.insert(ihdr.end(), {8, 2, 0, 0, 0});  // 8 bits, RGB, deflate, adaptive filtering, no interlace
  put_chunk(out, "IHDR", ihdr.data(), ihdr.size());
  put_chunk(out, "IDAT", z.data(), z.size());
  put_chunk(out, "IEND", nullptr, 0);
  return out;
}

void write_png(const std::filesystem::path& path, const RgbImage& img) {
  const auto bytes = encode_png(img);
  write_atomically(
      path, [&](std::ostream& os) { os.write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size())); },
      true);
}

}  // namespace hc
