// The mesh quality report every stage and the user rely on, shaped like Table 1 of Yamakawa,
// Gentilini, Shimada 2009: counts, volume ratio, scaled Jacobian, tet radius ratio, quad warp.
//
// Definitions (quadratic elements are measured on their corner nodes):
// - Scaled Jacobian (the paper's): at every corner where three edges meet, the triple product
//   of the three edge vectors divided by the product of their lengths; the element's value is
//   the minimum over those corners (a pyramid apex is not such a corner). Unnormalised, so an
//   ideal element scores: cube 1, right-angled prism corner 1, equilateral prism sqrt(3)/2,
//   regular tet 1/sqrt(2). <= 0 means inverted or degenerate.
// - Tet radius ratio: circumradius / (3 * inradius) (Verdict's normalisation): exactly 1 for the
//   regular tet, growing without bound for slivers and needles; a flat tet is +infinity.
//   (R/r without the factor 3 would be 3x larger.)
// - Quad warp: for each quad face of a hex, prism or pyramid, the angle between the normals of
//   the two triangles of each diagonal split; the face's warp is the larger of the two, in
//   degrees (0 for a planar convex quad).
// - Edge aspect ratio: longest / shortest corner-to-corner edge of the element (1 for a cube or
//   a regular tet; +infinity when an edge has zero length).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "mesh/mesh.h"

namespace hc {

// Element families reported, in the paper's column order.
enum class ElemFamily : std::uint8_t { Hex, Prism, Tet, Pyramid };
inline constexpr int kNumFamilies = 4;
ElemFamily family_of(ElemType t);
const char* to_string(ElemFamily f);  // "hex", "prism", "tet", "pyramid"

// Scaled Jacobian histogram: bin 0 counts values <= 0 (inverted or degenerate); bin k = 1..10
// counts values in ((k-1)/10, k/10], so a perfect 1.0 lands in bin 10.
inline constexpr int kJacobianBins = 11;

struct FamilyQuality {
  ElemFamily family = ElemFamily::Hex;
  std::size_t count = 0;
  std::size_t quadratic = 0;      // of which quadratic (tet10, prism15, hex20)
  double volume = 0;              // signed sum of element volumes
  double volume_ratio = 0;        // volume / total mesh volume (0 when the total is not positive)
  double min_scaled_jacobian = 0; // over the family's elements (0 when count == 0)
  double mean_scaled_jacobian = 0;
  std::int64_t worst_jacobian_element = -1;  // global element id (0-based) attaining the minimum
  std::array<std::size_t, kJacobianBins> jacobian_histogram{};
  double max_aspect_ratio = 0;
  double mean_aspect_ratio = 0;
  std::int64_t worst_aspect_element = -1;
};

struct QualityReport {
  std::size_t nodes = 0;
  std::size_t elements = 0;
  double total_volume = 0;
  std::array<FamilyQuality, kNumFamilies> families{};  // indexed by ElemFamily

  std::size_t tets = 0;            // number of tets measured for radius ratio
  double max_radius_ratio = 0;     // 0 when there is no tet
  double mean_radius_ratio = 0;
  std::int64_t worst_radius_element = -1;

  std::size_t quad_faces = 0;      // quad element faces measured (interior faces counted twice)
  double max_quad_warp_deg = 0;
  std::int64_t worst_warp_element = -1;
  int worst_warp_local_face = -1;  // local face index of that element (Abaqus S<n+1>)

  const FamilyQuality& family(ElemFamily f) const { return families[static_cast<int>(f)]; }
};

// Measures every element. Parallel over fixed chunks, so the result is identical on any
// number of threads. Throws Error(BadInput) on a missing or non-finite node (validate_references).
// Summary: counts, volumes and scaled Jacobians only (the same values as Full; edge aspect
// ratio, tet radius ratio and quad warp left at their "none measured" defaults), at a fraction
// of the cost, for progress statistics.
enum class QualityScope : std::uint8_t { Full, Summary };
QualityReport measure_quality(const Mesh& m, QualityScope scope = QualityScope::Full);

// Per-element figures, exposed for tests and for other stages that rank elements.
double tet_radius_ratio(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d);
double quad_warp_deg(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d);
double edge_aspect_ratio(ElemType t, std::span<const std::int32_t> nodes, std::span<const Vec3> xyz);

// Human table shaped like the paper's Table 1, followed by per-family detail lines.
std::string format_quality_table(const QualityReport& r, const std::string& title = {});
// The same data as JSON (infinities become null).
nlohmann::json quality_to_json(const QualityReport& r);

}  // namespace hc
