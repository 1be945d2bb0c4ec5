// A linear static analysis to put in an Abaqus/CalculiX deck, read from JSON (schema in README,
// section "FE decks"): material, supports, pressures and forces on named surfaces, outputs.
#pragma once

#include <array>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "mesh/vec3.h"

namespace hc {

struct FeMaterial {
  std::string name = "MATERIAL";
  double E = 0;                   // Young's modulus
  double nu = 0;                  // Poisson's ratio
  std::optional<double> density;  // written as *DENSITY when given
};

// A named surface made from others (patches, BOUNDARY, solids): faces of the union whose centroid
// passes every given filter.
struct FeSurfaceDef {
  std::string name;
  std::vector<std::string> from;
  std::optional<std::array<Vec3, 2>> box;        // centroid inside [min, max]
  std::optional<std::array<Vec3, 2>> half_space; // (point, normal): dot(centroid - point, normal) >= 0
  std::optional<Vec3> normal;                    // face unit normal . direction >= normal_min_cos
  double normal_min_cos = 0.5;
};

struct FeFixed {
  std::string surface;
  std::vector<int> dofs{1, 2, 3};  // 1 = x, 2 = y, 3 = z
  double value = 0;                // prescribed displacement
};
struct FePressure {
  std::string surface;
  double value = 0;  // positive pushes into the body (Abaqus/CalculiX sign)
};
struct FeForce {
  std::string surface;
  Vec3 total{};  // spread as a uniform traction: consistent nodal forces summing to total
};

struct FeAnalysis {
  std::string title;
  FeMaterial material;
  std::vector<FeSurfaceDef> surfaces;
  std::vector<FeFixed> fixed;
  std::vector<FePressure> pressure;
  std::vector<FeForce> force;
  bool frd = true;          // *NODE FILE U, *EL FILE S (results for viewers, .frd)
  std::vector<std::string> print_u;  // *NODE PRINT U of these node sets (.dat); JSON true = NALL
  bool print_s = false;     // *EL PRINT S at integration points (.dat)
  bool print_reactions = true;  // *NODE PRINT RF totals of each fixed surface (.dat)
};

// Throws BadInput naming origin and the offending key.
FeAnalysis parse_fe_analysis(const nlohmann::json& j, const std::string& origin = "analysis");
FeAnalysis read_fe_analysis(const std::filesystem::path& p);

}  // namespace hc
