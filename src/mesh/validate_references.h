// The precondition of every measure on a mesh: each element refers to existing nodes, and
// every used node has finite coordinates. Readers already guarantee it for files; meshes built
// in memory are checked here so that a bad one is a clear error, not a crash or NaN figures.
#pragma once

#include "mesh/mesh.h"

namespace hc {

// Throws Error(BadInput) naming the first element (0-based global id) that refers to a missing
// node, or the first used node with a non-finite coordinate.
void validate_references(const Mesh& m);

}  // namespace hc
