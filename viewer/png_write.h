// A minimal PNG encoder (8-bit RGB, zlib deflate) for screenshots; written atomically.
#pragma once

#include <cstdint>
#include <filesystem>
#include <vector>

namespace hc {

// An 8-bit RGB image, rows top to bottom, 3 bytes per pixel.
struct RgbImage {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgb;
  const std::uint8_t* pixel(int x, int y) const { return rgb.data() + 3 * (std::size_t(y) * width + x); }
};

// Encodes img as a PNG file (throws hc::Error BadInput when the destination cannot be written).
void write_png(const std::filesystem::path& path, const RgbImage& img);
// The PNG bytes of img (what write_png writes).
std::vector<std::uint8_t> encode_png(const RgbImage& img);

}  // namespace hc
