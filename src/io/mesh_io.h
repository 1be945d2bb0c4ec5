// Reading and writing meshes and surfaces; the format is chosen by the file extension.
// Volume: .msh (Gmsh, ASCII: 4.1 write; 4.1 and 2.2 read), .vtu (ASCII write; ASCII, binary,
// appended, zlib read), .vtk (legacy ASCII), .inp (Abaqus; no pyramids), .mesh (Medit; linear only).
// Region ids travel as Gmsh physical groups "region_<r>" (tag r+1), the VTK cell array "region",
// Abaqus element sets REGION_<r> and Medit references. Element order within a type is kept.
// Surface: .stl (ASCII or binary, auto-detected).
// Every reader throws hc::Error(BadInput) naming file, line/element and what is wrong; every
// writer writes atomically (util/atomic_file.h).
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "mesh/mesh.h"

namespace hc {

enum class MeshFormat { Msh41, Msh22, Vtu, VtkLegacy, Abaqus, Medit, Stl };

// From the extension (case-insensitive); throws BadInput for an unknown one. .msh means 4.1 for writing.
MeshFormat format_from_path(const std::filesystem::path& p);
const char* to_string(MeshFormat f);
// The format of an existing file: the extension, refined by content where one extension covers
// several (a .msh file's $MeshFormat version: Msh22 or Msh41). Throws BadInput like format_from_path.
MeshFormat detect_format(const std::filesystem::path& p);

Mesh read_mesh(const std::filesystem::path& p);
void write_mesh(const std::filesystem::path& p, const Mesh& m);
// The same readers on bytes already in memory (fuzzers, tests); name appears in error messages.
// f must be a volume format (not Stl).
Mesh read_mesh_from_memory(std::string_view data, MeshFormat f, const std::string& name = "<memory>");
// Which element types a format can hold (pyramids: not Abaqus; quadratic: not Medit).
bool format_supports(MeshFormat f, ElemType t);

// What the STL reader found about the surface, with counts and the first few examples.
struct SurfaceReport {
  bool binary = false;
  std::size_t input_triangles = 0;
  std::size_t merged_vertices = 0;      // after merging coincident vertices
  double merge_tolerance = 0;           // absolute, = relative tolerance x bounding-box diagonal
  std::size_t degenerate_triangles = 0; // zero area or repeated vertex after merging (removed)
  std::size_t duplicate_triangles = 0;  // same vertex set as an earlier triangle (kept)
  std::size_t open_edges = 0;           // used by one triangle
  std::size_t nonmanifold_edges = 0;    // used by more than two triangles
  std::size_t inconsistent_edges = 0;   // used twice in the same direction
  std::size_t nonmanifold_vertices = 0; // more than one fan of triangles around the vertex
  std::size_t components = 0;
  double enclosed_volume = 0;           // signed: positive when normals point outward
  std::vector<std::string> examples;    // "open edge between vertices 3 (x,y,z) and 7 (...)", first few
  bool closed() const { return open_edges == 0; }
  bool manifold() const { return nonmanifold_edges == 0 && nonmanifold_vertices == 0; }
  bool oriented() const { return inconsistent_edges == 0; }
};

struct StlReadOptions {
  double relative_merge_tolerance = 1e-9;  // x bounding-box diagonal
};

// Reads an STL, merges coincident vertices, drops degenerate triangles, fills report if given.
Surface read_stl(const std::filesystem::path& p, SurfaceReport* report = nullptr,
                 const StlReadOptions& opt = {});
Surface read_stl_from_memory(std::string_view data, const std::string& name, SurfaceReport* report = nullptr,
                             const StlReadOptions& opt = {});
// Binary STL (or ASCII when ascii = true), atomically.
void write_stl(const std::filesystem::path& p, const Surface& s, bool ascii = false);
// Recomputes the report's topology and volume figures for a surface already in memory.
SurfaceReport analyse_surface(const Surface& s);

}  // namespace hc
