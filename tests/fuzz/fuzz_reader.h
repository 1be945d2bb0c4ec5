// One libFuzzer entry point per reader: the bytes go straight to the in-memory parser (the same
// code read_mesh/read_stl run on a file). A reader may only answer with a mesh or hc::Error;
// anything else (a crash, a sanitizer report, another exception, a hang) is a finding.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string_view>

#include "io/mesh_io.h"
#include "util/error.h"

#define HC_FUZZ_VOLUME_READER(FORMAT)                                                       \
  extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {       \
    try {                                                                                   \
      hc::read_mesh_from_memory(std::string_view(reinterpret_cast<const char*>(data), size), \
                                hc::MeshFormat::FORMAT, "fuzz");                            \
    } catch (const hc::Error&) {                                                            \
    }                                                                                       \
    return 0;                                                                               \
  }
