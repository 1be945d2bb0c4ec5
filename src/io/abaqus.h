// Abaqus / CalculiX input decks (.inp): the mesh part (*NODE, *ELEMENT, element sets). A deck
// writer (node sets, surfaces, materials, steps) builds on write_abaqus by writing its own
// keywords after it; node n is written as n + 1 and element g (global id) as g + 1.
#pragma once

#include <filesystem>
#include <ostream>
#include <string>

#include "mesh/mesh.h"

namespace hc {

struct AbaqusWriteOptions {
  std::string heading = "hexconform mesh";  // *HEADING text (one line)
  bool type_elsets = true;    // ELSET=E<TYPE> on each *ELEMENT (e.g. EC3D8) and EALL listing them
  bool region_elsets = true;  // *ELSET, ELSET=REGION_<r> for each region id
};

// "C3D4", "C3D6", "C3D8", "C3D10", "C3D15", "C3D20"; throws BadInput for a pyramid (no such
// element in CalculiX).
const char* abaqus_element_name(ElemType t);
// Set name for region r: "REGION_<r>".
std::string abaqus_region_set(std::int32_t r);

// Writes *HEADING, *NODE (NSET=NALL), one *ELEMENT block per mesh block, and element sets.
// At most 16 entries per data line (continuation lines end with a comma), lines <= 132 chars.
void write_abaqus(std::ostream& os, const Mesh& m, const AbaqusWriteOptions& opt = {});

}  // namespace hc
