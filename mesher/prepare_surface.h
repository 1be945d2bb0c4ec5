// Checks a triangulated surface for what a volume mesher needs (closed, manifold, consistently
// and outward oriented, no degenerate triangle, no self-intersection), optionally repairs what
// can be repaired safely, and remeshes it isotropically to a target edge length while keeping
// sharp feature edges and staying on the input surface.
#pragma once

#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "mesh/mesh.h"

namespace hc {

struct PrepareOptions {
  // Repair what can be repaired: inconsistent or inward orientation, duplicate triangles, small
  // holes. Without it such defects are reported as errors.
  bool repair = false;
  // A hole is "small" (filled by repair) when its boundary is at most this fraction of the
  // bounding-box diagonal long.
  double max_hole_perimeter = 0.1;
  // Edges where the normals of the two triangles differ by more than this (degrees) are sharp
  // feature edges: remeshing keeps them.
  double feature_angle_deg = 60;
  // Target edge length of the remeshed surface (absolute units); 0 keeps the input triangles,
  // unless target_edge_for gives one: it is called with the checked (and repaired) surface, so
  // that a length derived from the volume sees the volume after orientation repairs.
  double target_edge = 0;
  std::function<double(const Surface&)> target_edge_for;
  int remesh_iterations = 5;
  // Where the remeshed surface is farther than this fraction of target_edge from the input
  // (either way: curved or thin parts, edges blunter than the feature angle), it is remeshed
  // finer, the edge length halved up to refine_levels times. 0 turns this off.
  double chord_tolerance = 0.15;
  int refine_levels = 2;
  // Measure the prepared surface's distance from the input (PrepareReport::distance_*). Off,
  // the caller may measure it (hausdorff_distance at distance_spacing), e.g. alongside later work.
  bool measure_distance = true;
  std::function<void(double)> progress;  // fraction done in [0,1]; may be empty
};

struct PrepareReport {
  std::size_t input_vertices = 0, input_triangles = 0;
  // Repairs made (all zero without --repair).
  std::size_t removed_duplicates = 0, flipped_triangles = 0, filled_holes = 0, hole_triangles = 0;
  std::size_t components = 0, voids = 0;
  std::size_t feature_edges = 0, corners = 0;
  // Sharp edges not kept: chains shorter than the target edge that touch no other chain or
  // close around one or two triangles (noise on scanned surfaces).
  std::size_t dropped_feature_edges = 0;
  std::size_t vertices = 0, triangles = 0;
  double input_volume = 0, volume = 0, input_area = 0, area = 0;
  double min_edge = 0, mean_edge = 0, max_edge = 0;
  // Approximate two-sided Hausdorff distance between the input and the prepared surface, from
  // samples distance_spacing apart (0 when not remeshed).
  double distance_input_to_output = 0, distance_output_to_input = 0, distance_spacing = 0;
  bool remeshed = false;
  std::size_t collapsed_edges = 0;  // input edges below 0.15 target collapsed before remeshing
  std::size_t refined_faces = 0;  // faces remeshed finer, summed over the levels
  int refine_levels = 0;          // halvings of the edge length used
  std::size_t projected_vertices = 0;  // vertices left off the input by the refinement, put onto it
  std::size_t flipped_caps = 0;  // edges flipped to take out triangles with an angle over 150 degrees
  bool features_kept = false;  // sharp edges were constrained (dropped when they fold the surface)
  std::string remesh_note;  // why remeshing fell back, when it did
  nlohmann::json to_json() const;
};

// Throws hc::Error(BadInput) naming the first defect(s) with triangle/vertex ids (0-based, as in
// the input) and coordinates, unless opt.repair fixes them. The result is closed, manifold,
// outward oriented and free of self-intersections. void_points receives one point inside each
// enclosed void (an inner, inward-facing component), for the tetrahedralizer's hole list.
Surface prepare_surface(const Surface& input, const PrepareOptions& opt = {}, PrepareReport* report = nullptr,
                        std::vector<Vec3>* void_points = nullptr);

}  // namespace hc
