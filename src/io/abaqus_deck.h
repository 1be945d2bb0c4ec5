// A complete Abaqus/CalculiX input deck: the mesh (io/abaqus.h write_abaqus: heading, nodes,
// elements per type, element sets per type and region), then node sets and element-face
// surfaces for the whole boundary, each feature patch, each STL solid and each surface the
// analysis defines, and, with an analysis, the material, section and one linear static step.
// Optionally converts to quadratic elements first, mid-edge nodes projected onto the input STL.
#pragma once

#include <cstddef>
#include <filesystem>
#include <ostream>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "io/fe_analysis.h"
#include "mesh/geometry.h"
#include "mesh/make_quadratic.h"
#include "mesh/mesh.h"
#include "mesh/topology.h"

namespace hc {

struct FeDeckOptions {
  int order = 1;                     // 2: tet10 / prism15 / hex20 (C3D10 / C3D15 / C3D20)
  const Surface* surface = nullptr;  // input STL: patches by STL triangles, curved mid-edge nodes
  double feature_angle_deg = 30;     // patch split angle
  const FeAnalysis* analysis = nullptr;  // null: mesh and sets only
  std::string heading = "hexconform";  // the *HEADING line: tool, version, input, options
  std::vector<std::string> comments;   // more "** " lines after the mesh (e.g. the full command)
};

// One named face set of the deck (a *SURFACE and an *NSET of the same name).
struct FeSurfaceSummary {
  std::string name;
  std::string kind;   // "boundary", "patch", "solid", "analysis"
  std::string solid;  // STL solid of a patch, if any
  std::size_t faces = 0, nodes = 0;
  double area = 0;
  Vec3 centroid{}, mean_normal{};
  BoundingBox box;
  // Least-squares cylinder through the faces (corner nodes and face normals), so scripts can find bores
  // and bosses: valid when the normals spread around an axis; trust it when rms << radius.
  struct Cylinder {
    bool valid = false;
    Vec3 axis{}, point{};  // unit axis, a point on it (at the patch's centroid height)
    double radius = 0;
    bool hole = false;     // normals point at the axis (a bore), else away (a boss)
    double rms = 0;        // area-weighted distance of the face corners from the fit
  } cylinder;
};

// The cylinder fit of a set of faces (see FeSurfaceSummary::Cylinder).
FeSurfaceSummary::Cylinder fit_cylinder(const Mesh& m, const std::vector<ElementFace>& faces);

struct FeDeckReport {
  std::size_t nodes = 0, elements = 0;
  std::vector<std::pair<ElemType, std::size_t>> element_counts;
  std::vector<FeSurfaceSummary> surfaces;
  QuadraticReport quadratic;  // when order = 2
};

// Throws BadInput for pyramids (CalculiX has none), unknown surface names in the analysis, or
// an analysis surface that selects no face. The mesh must be conformal for the boundary to mean
// the part's surface.
FeDeckReport write_fe_deck(std::ostream& os, const Mesh& mesh, const FeDeckOptions& opt);
// Same, written atomically to path.
FeDeckReport write_fe_deck(const std::filesystem::path& path, const Mesh& mesh, const FeDeckOptions& opt);

// The report as the CLI prints it: counts per type, quadratic conversion, one line per surface.
void print_deck_report(std::ostream& os, const FeDeckReport& r);

// The surfaces of a report as JSON (name, kind, faces, nodes, area, centroid, normal, box).
nlohmann::json to_json(const FeDeckReport& r);

// An Abaqus name: a letter first, then letters, digits, '_' ; at most 80 characters.
bool is_abaqus_name(const std::string& s);
// The nearest Abaqus name (invalid characters to '_', 'S' prefix where needed, cut to max_len).
std::string to_abaqus_name(const std::string& s, std::size_t max_len = 80);

}  // namespace hc
