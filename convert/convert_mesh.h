// The paper's conversion end to end: a volume mesh of hexes, prisms, tets (and pyramids, which are
// split first), possibly with non-conformal quad-triangle contacts, into a conformal mesh of
// hexes, prisms and tets only.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "mesh/mesh.h"

namespace hc {

struct ConvertOptions {
  bool legalise = true;          // split locally what violates the input rules, where possible
  bool suppress_caps = true;     // section 5
  bool smooth = true;            // interior-node smoothing, never inverts
  bool remove_centre_nodes = true;
  bool optimise_templates = true;  // per-hex interior node optimisation
  int threads = 0;               // 0 = all cores
  bool verify = true;            // run check_mesh on the result (verify_conversion)
  // Progress callback: stage name and fraction done in [0,1]; may be empty.
  std::function<void(const std::string&, double)> progress;
};

struct ConvertReport;  // defined in convert/convert_report.h (statistics, JSON)

// Throws hc::Error(BadInput) naming the rule and element ids when the input violates a
// section-4 rule that cannot be legalised (or legalisation is off). The output always passes
// check_mesh(); with opt.verify, a result that would not throws hc::Error(Validation).
// Node ids: the used input nodes keep their relative order and come first.
Mesh convert_mesh(const Mesh& input, const ConvertOptions& opt = {}, ConvertReport* report = nullptr);

// What opt.verify does: throws hc::Error(Validation) naming the rules and the first element when
// check_mesh refuses m. For a caller that verifies the result itself (alongside later work).
void verify_conversion(const Mesh& m);

}  // namespace hc
