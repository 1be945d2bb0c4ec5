// libFuzzer target: the STL reader, ASCII and binary, with the surface analysis it runs.
#include "fuzz_reader.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    hc::SurfaceReport rep;
    hc::read_stl_from_memory(std::string_view(reinterpret_cast<const char*>(data), size), "fuzz.stl", &rep);
  } catch (const hc::Error&) {
  }
  return 0;
}
