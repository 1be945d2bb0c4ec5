// The FE deck options shared by `hexconform deck` and `hexconform mesh` (for .inp outputs):
// --order, --analysis, --feature-angle. Header-only so any cmd_*.cpp can add them.
#pragma once

#include <CLI/CLI.hpp>
#include <filesystem>
#include <memory>
#include <string>

#include "io/abaqus_deck.h"
#include "io/fe_analysis.h"

namespace hc::cli {

struct DeckCliOptions {
  int order = 1;
  std::string analysis;  // JSON file, empty: none
  double feature_angle = 30;

  // angle_flag: `mesh` has a --feature-angle of its own (surface preparation), so it names this
  // one differently (e.g. --patch-angle).
  void add_to(CLI::App& app, const std::string& angle_flag = "--feature-angle") {
    app.add_option("--order", order, "element order in the .inp deck: 1 (C3D8/C3D6/C3D4) or 2 "
                                      "(C3D20/C3D15/C3D10, boundary mid-edge nodes on the input surface)")
        ->check(CLI::IsMember({1, 2}))
        ->capture_default_str();
    app.add_option("--analysis", analysis, "JSON file with material, supports and loads (README: FE decks): "
                                           "writes a complete linear static CalculiX/Abaqus deck")
        ->check(CLI::ExistingFile);
    app.add_option(angle_flag, feature_angle, "boundary patches P1..Pn split where face normals differ "
                                                     "by more than this (degrees)")
        ->check(CLI::Range(0.0, 180.0))
        ->capture_default_str();
  }

  // Fills opt (analysis read into *holder, which must outlive opt).
  void apply(FeDeckOptions& opt, std::unique_ptr<FeAnalysis>& holder) const {
    opt.order = order;
    opt.feature_angle_deg = feature_angle;
    if (!analysis.empty()) {
      holder = std::make_unique<FeAnalysis>(read_fe_analysis(analysis));
      opt.analysis = holder.get();
    }
  }

  std::string describe() const {
    std::string s = "order " + std::to_string(order) + ", feature angle " + CLI::detail::to_string(feature_angle);
    if (!analysis.empty()) s += ", analysis " + std::filesystem::path(analysis).filename().string();
    return s;
  }
};

}  // namespace hc::cli
