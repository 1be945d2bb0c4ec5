// What the viewer draws, built on the CPU without OpenGL: per-mesh data made once (face table,
// element quality, extents), and for each filter and colouring the triangles and edge lines of
// the visible faces.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "colour_map.h"
#include "element_filter.h"
#include "mesh/geometry.h"
#include "mesh/mesh.h"
#include "visible_faces.h"

namespace hc {

// Built once per mesh.
struct ViewData {
  const Mesh* mesh = nullptr;
  FaceTable faces;
  std::vector<double> quality;             // min scaled Jacobian per global element id
  std::vector<std::uint32_t> block_start;  // global id of each block's first element
  BoundingBox box;                         // of the nodes used by elements
  Vec3 centre{};                           // drawing origin (float precision near the mesh)
  double radius = 1;                       // half the bounding-box diagonal
  std::array<std::size_t, kNumElemTypes> count{};  // elements per type
};
ViewData make_view_data(const Mesh& m);

// Vertex arrays ready for glDrawArrays, coordinates relative to ViewData::centre.
struct SceneArrays {
  std::vector<float> tri_xyz, tri_normal;  // 3 floats per vertex, 3 vertices per triangle
  std::vector<std::uint8_t> tri_rgb;       // 3 bytes per vertex
  std::vector<float> line_xyz;             // 2 vertices per element edge of a visible face
  std::vector<std::uint8_t> line_rgb;
  // With a quality threshold: the whole mesh's boundary triangles, drawn as a faint ghost so that
  // the poor elements are seen in place.
  std::vector<float> ghost_xyz;
  std::size_t faces = 0;                   // visible faces
  double mean_edge = 0;                    // mean edge length of the visible faces (world units)
  std::size_t kept = 0;                    // kept elements
  std::array<std::size_t, kNumElemTypes> kept_count{};  // per type
  double kept_min_quality = 0;             // lowest scaled Jacobian among kept elements
};
SceneArrays build_scene(const ViewData& d, const ElementFilter& f, ColourBy colour);

}  // namespace hc
