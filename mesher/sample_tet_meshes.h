// Tet meshes whose recombination is known or measurable, for tests and benchmarks: structured
// blocks of cubes cut into 5 or 6 tets (every cube must come back as a hex), and TetGen's Delaunay
// tetrahedralization of a jittered lattice in a box (what lattice-like vertex placement gives).
#pragma once

#include <cstdint>

#include "mesh/mesh.h"

namespace hc {

enum class CubeSplit { Five, Six };

// nx*ny*nz unit cubes, each cut into 5 tets (alternating so that faces match) or 6 tets (around the
// main diagonal), all positively oriented.
Mesh structured_tet_block(int nx, int ny, int nz, CubeSplit split);

// The (nx+1)(ny+1)(nz+1) lattice points of a box of unit cells, each moved by up to `jitter` (a
// fraction of the cell) along the directions that keep it on its box faces, tetrahedralized by
// TetGen (Delaunay, no added points). Deterministic for a seed.
Mesh jittered_lattice_tets(int nx, int ny, int nz, double jitter, std::uint32_t seed);

}  // namespace hc
