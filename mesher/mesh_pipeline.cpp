#include "mesher/mesh_pipeline.h"

#include <sys/resource.h>

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <exception>
#include <future>
#include <memory>
#include <optional>
#include <utility>

#include "check/check_mesh.h"
#include "convert/convert_mesh.h"
#include "convert/convert_report.h"
#include "io/mesh_io.h"
#include "mesh/geometry.h"
#include "mesher/fit_boundary.h"
#include "mesher/flip_tets.h"
#include "mesher/improve_nodes.h"
#include "mesher/pillow_boundary.h"
#include "mesher/mesh_size.h"
#include "mesher/peel_slivers.h"
#include "mesher/grid_planar_faces.h"
#include "mesher/place_points.h"
#include "mesher/prepare_surface.h"
#include "mesher/recombine.h"
#include "mesher/stage_progress.h"
#include "mesher/surface_distance.h"
#include "mesher/triangle_search.h"
#include "quality/mesh_quality.h"
#include "util/atomic_file.h"
#include "util/error.h"

namespace hc {

const char* to_string(StopAfter s) {
  switch (s) {
    case StopAfter::Tets: return "tets";
    case StopAfter::HexDominant: return "hexdom";
    case StopAfter::Conformal: return "conformal";
  }
  return "?";
}

StopAfter parse_stop_after(const std::string& s) {
  if (s == "tets") return StopAfter::Tets;
  if (s == "hexdom") return StopAfter::HexDominant;
  if (s == "conformal") return StopAfter::Conformal;
  throw Error(ErrorKind::BadInput, fmt::format("unknown stage '{}' for --stop-after", s), {},
              "choose tets, hexdom or conformal");
}

namespace {

// The worst scaled Jacobian of any element (1 for an empty mesh).
double min_element_quality(const Mesh& m) {
  const std::vector<double> q = element_min_scaled_jacobians(m);
  return q.empty() ? 1.0 : *std::min_element(q.begin(), q.end());
}

// The number of element types whose worst is below target.
int types_below(const Mesh& m, double target) {
  const auto worst = type_minima(m);
  return static_cast<int>(std::count_if(worst.begin(), worst.end(), [target](double w) { return w < target; }));
}

std::string types_are(int n) { return n == 1 ? "1 element type" : fmt::format("{} element types", n); }

// The worst element of the mesh that the check stage will write of an attempt: the mesh, else
// the one before the boundary layer, else the one before the fit, whichever passes the check
// first (-1 if none does); mesh_worst is the mesh's own. When the mesh itself passes, the other
// two are not needed and go. Also the number of element types whose worst is below target
// (kNumElemTypes if none passes).
struct Settled {
  double worst = -1;
  int types_below = kNumElemTypes;
  std::string fallback;  // which mesh, when not the mesh itself: "without the boundary layer"
  // The mesh's own check, when it passed, with its boundary faces: the check stage's, as long as
  // the mesh does not change before it (a second check took 0.09 s of pillow_block_prt2's 1.3 s).
  std::optional<CheckReport> check;
  std::vector<ElementFace> boundary;
  // The better of two attempts: the better worst element (what a solver feels), then fewer
  // types below the target. Fewer types first kept a mesh with a 0.031 tet over one whose worst
  // was 0.172 (conrod_linkrod2's default size moved by 1e-14).
  bool better_than(const Settled& o) const {
    return worst != o.worst ? worst > o.worst : types_below < o.types_below;
  }
};
Settled settled_worst(const Mesh& m, double mesh_worst, std::optional<Mesh>& unlayered, std::optional<Mesh>& unfitted,
                      double target) {
  // No type is below the target when the worst element is not.
  const auto types = [target](const Mesh& x, double worst) { return worst >= target ? 0 : types_below(x, target); };
  Settled s;
  CheckOptions co;
  co.boundary = &s.boundary;
  if (CheckReport cr = check_mesh(m, co); cr.passed()) {
    unlayered.reset();
    unfitted.reset();
    s.worst = mesh_worst;
    s.types_below = types(m, mesh_worst);
    s.check = std::move(cr);
    return s;
  }
  s.boundary.clear();
  for (const auto& [before, what] : {std::pair{&unlayered, "without the boundary layer"}, std::pair{&unfitted, "before the boundary fit"}})
    if (*before && check_mesh(**before).passed()) {
      s.worst = min_element_quality(**before);
      s.types_below = types(**before, s.worst);
      s.fallback = what;
      return s;
    }
  return s;
}

// x H: the spacing of the face samples that measure the output's distance from the input (the
// sampler takes every vertex and samples along the edges too). H/4, as the acceptance test
// measures it, took 0.15 s of pillow_block's 1.2 s; H, 0.03 s, and within 0.04 H of it on
// five samples (the farthest spots were input vertices at rims and tips).
constexpr double kDistanceSpacing = 1.0;

// The stages of one build from the prepared surface: points, tets, recombine, convert, fit,
// pillow, flip (as far as the options go).
int attempt_stage_count(const PipelineOptions& opt) {
  int n = 2;
  if (opt.stop_after != StopAfter::Tets) ++n;
  if (opt.stop_after == StopAfter::Conformal) n += 2 + (opt.pillow_thickness > 0 ? 1 : 0) + (opt.flip_tets ? 1 : 0);
  return n;
}

// A stage's qualifier with one more item: "", "layer 0.2" -> "layer 0.2";
// "plain lattice", "layer 0.2" -> "plain lattice, layer 0.2".
std::string qualified(const std::string& qualifier, const std::string& item) {
  return qualifier.empty() ? item : qualifier + ", " + item;
}

// "tets.vtu", "plain" -> "tets.plain.vtu"
std::string infixed(const std::string& file, const std::string& infix) {
  const std::size_t dot = file.rfind('.');
  return file.substr(0, dot) + "." + infix + file.substr(dot);
}

double peak_memory_mb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_maxrss) / 1024.0;  // Linux reports kilobytes
}

// The element with the lowest scaled Jacobian and where it is.
struct WorstElement {
  std::int64_t id = -1;  // global, 0-based (hexconform quality's numbering)
  ElemFamily family = ElemFamily::Hex;
  double scaled_jacobian = 1;
  Vec3 at;  // the mean of its nodes
};

WorstElement worst_element(const Mesh& m, const QualityReport& q) {
  WorstElement w;
  for (const FamilyQuality& f : q.families) {
    if (f.count == 0) continue;
    if (w.id < 0 || f.min_scaled_jacobian < w.scaled_jacobian)
      w.id = f.worst_jacobian_element, w.family = f.family, w.scaled_jacobian = f.min_scaled_jacobian;
  }
  if (w.id < 0) return w;
  const auto nodes = m.element(m.ref(static_cast<std::size_t>(w.id)));
  Vec3 sum{0, 0, 0};
  for (const std::int32_t v : nodes) sum = sum + m.nodes[static_cast<std::size_t>(v)];
  w.at = (1.0 / static_cast<double>(nodes.size())) * sum;
  return w;
}

std::size_t count_below(const Mesh& m, double scaled_jacobian) {
  const std::vector<double> q = element_min_scaled_jacobians(m);
  return static_cast<std::size_t>(std::count_if(q.begin(), q.end(), [&](double x) { return x < scaled_jacobian; }));
}

// "1 element is" / "12 elements are"
std::string elements_are(std::size_t n) { return thousands(n) + (n == 1 ? " element is" : " elements are"); }

// Counts, volume and the worst scaled Jacobian per family: what each mesh stage reports.
nlohmann::json mesh_summary(const Mesh& m, const QualityReport& q) {
  nlohmann::json j{{"nodes", m.nodes.size()}, {"elements", m.num_elements()}, {"volume", q.total_volume}};
  for (int t = 0; t < kNumElemTypes; ++t) {
    const auto type = static_cast<ElemType>(t);
    if (const std::size_t n = m.num_elements(type)) j["counts"][to_string(type)] = n;
  }
  for (const FamilyQuality& f : q.families) {
    if (!f.count) continue;
    j["min_scaled_jacobian"][to_string(f.family)] = f.min_scaled_jacobian;
    j["volume_ratio"][to_string(f.family)] = f.volume_ratio;
  }
  return j;
}

std::string count_line(const Mesh& m) {
  std::string s;
  const std::pair<ElemType, const char*> kinds[] = {
      {ElemType::Hex8, "hexes"}, {ElemType::Prism6, "prisms"}, {ElemType::Pyramid5, "pyramids"}, {ElemType::Tet4, "tets"}};
  for (auto [t, name] : kinds)
    if (const std::size_t n = m.num_elements(t)) s += (s.empty() ? "" : ", ") + thousands(n) + " " + name;
  return s + ", " + thousands(m.nodes.size()) + " nodes";
}

nlohmann::json surface_read_json(const SurfaceReport& r) {
  return {{"binary", r.binary},
          {"input_triangles", r.input_triangles},
          {"merged_vertices", r.merged_vertices},
          {"merge_tolerance", r.merge_tolerance},
          {"degenerate_triangles", r.degenerate_triangles},
          {"duplicate_triangles", r.duplicate_triangles},
          {"open_edges", r.open_edges},
          {"nonmanifold_edges", r.nonmanifold_edges},
          {"inconsistent_edges", r.inconsistent_edges},
          {"nonmanifold_vertices", r.nonmanifold_vertices},
          {"components", r.components},
          {"enclosed_volume", r.enclosed_volume},
          {"examples", r.examples}};
}

nlohmann::json tetgen_json(const TetgenReport& r) {
  return {{"surface_points", r.surface_points}, {"surface_triangles", r.surface_triangles},
          {"inserted_points", r.inserted_points}, {"interior_nodes", r.interior_nodes},
          {"unused_points", r.unused_points},     {"switches", r.switches}};
}

nlohmann::json recombine_json(const RecombineReport& r) {
  return {{"input_tets", r.input_tets},
          {"hexes", r.hexes},
          {"prisms", r.prisms},
          {"tets", r.tets},
          {"hex_volume_ratio", r.hex_volume_ratio},
          {"prism_volume_ratio", r.prism_volume_ratio},
          {"tet_volume_ratio", r.tet_volume_ratio},
          {"hexes_from_prism_pairs", r.hexes_from_prism_pairs},
          {"hexes_from_tet_groups", r.hexes_from_tet_groups},
          {"rejected_for_requirements", r.rejected_for_requirements},
          {"hex_candidates", r.hex_candidates},
          {"prism_candidates", r.prism_candidates},
          {"prisms_broken", r.prisms_broken},
          {"flat_tets_taken_in", r.flat_tets_taken_in},
          {"hexes_among_tets_dropped", r.hexes_among_tets_dropped}};
}

class Runner {
 public:
  Runner(const PipelineOptions& opt, int stages) : opt_(opt), progress_(opt.quiet, stages) {}

  // Runs f(record) as the named stage; f returns the one-line summary printed after the time.
  // A stage run again has a qualifier saying what differs ("layer 0.2", see qualified): the
  // report names it "pillow boundary (layer 0.2)", the console shows the plain name, so that
  // the times stay in one column, and puts the qualifier before the summary.
  template <class F>
  void stage(const std::string& name, F&& f) {
    stage(name, "", std::forward<F>(f));
  }
  template <class F>
  void stage(const std::string& name, const std::string& qualifier, F&& f) {
    StageRecord rec;
    rec.name = qualifier.empty() ? name : name + " (" + qualifier + ")";
    const std::string which = qualifier.empty() ? "" : qualifier + ": ";
    progress_.begin(name);
    std::string summary;
    try {
      summary = f(rec);
    } catch (...) {
      rec.seconds = progress_.end(which + "failed");
      rec.peak_memory_mb = peak_memory_mb();
      stages_.push_back(std::move(rec));
      throw;
    }
    rec.seconds = progress_.end(which + summary);
    rec.peak_memory_mb = peak_memory_mb();
    stages_.push_back(std::move(rec));
  }
  std::function<void(double)> fraction() {
    return [this](double f) { progress_.update(f); };
  }
  std::function<void(const std::string&, double)> named_fraction() {
    return [this](const std::string&, double f) { progress_.update(f); };
  }
  void keep(const std::string& file, const Mesh& m) {
    if (!opt_.keep_dir.empty()) write_mesh(opt_.keep_dir / file, m);
  }
  void keep(const std::string& file, const Surface& s) {
    if (!opt_.keep_dir.empty()) write_stl(opt_.keep_dir / file, s);
  }
  // The stage's mesh in its record's "mesh" (mesh_summary): measured in the background, on a
  // copy, while the next stage runs; in the record once summaries_done() returns. One copy at
  // a time: the summary before is waited for (it is done by then, unless the cores were busy).
  void summarize(const Mesh& m) {
    if (!summaries_.empty()) summaries_.back().second.wait();
    summaries_.push_back({stages_.size(), std::async(std::launch::async, [copy = m] {
                            return mesh_summary(copy, measure_quality(copy, QualityScope::Summary));
                          })});
  }
  void summaries_done() {
    for (auto& [stage, summary] : summaries_) {
      try {
        stages_[stage].stats["mesh"] = summary.get();
      } catch (const std::exception& e) {  // a mesh that cannot be measured: the stage's own error says why
        stages_[stage].stats["mesh"] = {{"error", e.what()}};
      }
    }
    summaries_.clear();
  }
  std::vector<StageRecord>& stages() { return stages_; }
  void add_stages(int n) { progress_.add_stages(n); }
  void note(const std::string& text) { progress_.note(text); }

 private:
  const PipelineOptions& opt_;
  StageProgress progress_;
  std::vector<StageRecord> stages_;
  std::vector<std::pair<std::size_t, std::future<nlohmann::json>>> summaries_;  // (stage, its summary)
};

nlohmann::json options_json(const PipelineOptions& o) {
  return {{"size", o.size},
          {"target_elements", o.target_elements},
          {"stop_after", to_string(o.stop_after)},
          {"repair", o.repair},
          {"feature_angle_deg", o.feature_angle_deg},
          {"threads", o.threads},
          {"boundary_layers", o.boundary_layers},
          {"grid_planar_faces", o.grid_planar_faces},
          {"lattice_retry", o.lattice_retry},
          {"hex_min_scaled_jacobian", o.hex_min_scaled_jacobian},
          {"among_tets_min_scaled_jacobian", o.among_tets_min_scaled_jacobian},
          {"pillow_thickness", o.pillow_thickness},
          {"flip_tets", o.flip_tets},
          {"collapse_edges", o.collapse_edges},
          {"collapse_boundary_move", o.collapse_boundary_move},
          {"joint_moves", o.joint_moves},
          {"slide_boundary", o.slide_boundary},
          {"split_edges", o.split_edges},
          {"peel_slivers", o.peel_slivers},
          {"boundary_edge_removal", o.boundary_edge_removal},
          {"flip_rounds", o.flip_rounds},
          {"layer_thicknesses_to_retry", o.layer_thicknesses_to_retry},
          {"layer_retry_below", o.layer_retry_below},
          {"max_boundary_distance", o.max_boundary_distance},
          {"min_scaled_jacobian", o.min_scaled_jacobian},
          {"tetgen_radius_edge", o.tetgen.radius_edge},
          {"tetgen_min_dihedral_deg", o.tetgen.min_dihedral_deg}};
}

void write_report(const std::filesystem::path& p, const nlohmann::json& j) {
  write_atomically(p, [&](std::ostream& os) { os << j.dump(2) << "\n"; });
}

// Everything after reading: the stages on a surface, check, optional write.
PipelineResult run(const Surface& input, const std::vector<std::filesystem::path>& outputs, const PipelineOptions& opt,
                   Runner& run, nlohmann::json& report) {
  PipelineResult res;
  if (!opt.keep_dir.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(opt.keep_dir, ec);
    if (ec) throw Error(ErrorKind::BadInput, fmt::format("cannot create --keep folder {}: {}", opt.keep_dir.string(), ec.message()));
  }
  if (opt.size < 0 || !std::isfinite(opt.size))
    throw Error(ErrorKind::BadInput, fmt::format("--size must be positive, not {}", opt.size));

  // Prepare: check (and repair) at the input, then remesh at 2H.
  Surface surface;
  std::vector<Vec3> voids;
  double H = opt.size;
  double distance_spacing = 0;
  double input_volume = 0;  // what the input encloses once repaired
  run.stage("prepare surface", [&](StageRecord& rec) {
    PrepareOptions po;
    po.repair = opt.repair;
    po.feature_angle_deg = opt.feature_angle_deg;
    po.measure_distance = false;  // below, in the background
    po.progress = run.fraction();
    // The default size from the volume as repaired (an outward-facing void would count twice).
    if (H == 0)
      po.target_edge_for = [&](const Surface& checked) { return 2 * (H = default_mesh_size(checked, opt.target_elements)); };
    else
      po.target_edge = 2 * H;
    PrepareReport pr;
    surface = prepare_surface(input, po, &pr, &voids);
    distance_spacing = pr.distance_spacing;
    input_volume = pr.input_volume;
    rec.stats = pr.to_json();
    if (pr.remeshed) rec.stats["distance_input_to_output"] = rec.stats["distance_output_to_input"] = nullptr;
    rec.stats["size"] = H;
    rec.stats["build_size"] = 2 * H;
    rec.stats["size_from_default"] = opt.size == 0;
    return fmt::format("{} triangles, H = {:.4g}{}", thousands(pr.triangles), H, pr.remeshed ? "" : " (not remeshed)");
  });
  res.size = H;
  report["size"] = H;
  const std::size_t prepare_stage = run.stages().size() - 1;

  // On the core that the serial stages (place points, TetGen, recombination) leave idle: the
  // search over the input that fit boundary and edge contraction project onto, then the prepared
  // surface's distance from the input as read, a report figure (on a copy: place points may
  // change the surface).
  struct Background {
    std::unique_ptr<TriangleSearch> input_search;
    SurfaceDistance distance;
  };
  const std::shared_future<Background> background =
      std::async(std::launch::async, [&input, prepared = surface, H, distance_spacing, fit = opt.stop_after == StopAfter::Conformal] {
        Background b;
        // Pieces about 4 final edges long, as fit_boundary's own.
        if (fit || distance_spacing > 0) b.input_search = std::make_unique<TriangleSearch>(input, 4 * H);
        if (distance_spacing > 0) b.distance = hausdorff_distance(input, prepared, distance_spacing, b.input_search.get());
        return b;
      }).share();
  bool distance_reported = false;
  const auto joined = [&]() -> const Background& {
    const Background& b = background.get();  // rethrows what the background threw, on every call
    if (!distance_reported && distance_spacing > 0) {
      nlohmann::json& stats = run.stages()[prepare_stage].stats;
      stats["distance_input_to_output"] = b.distance.a_to_b;
      stats["distance_output_to_input"] = b.distance.b_to_a;
    }
    distance_reported = true;
    return b;
  };

  Mesh mesh;
  std::optional<Mesh> unfitted;   // the converted mesh before fit boundary, in case the fit breaks it
  std::optional<Mesh> unlayered;  // the fitted mesh before the boundary layer, in case the layer breaks it
  // The lattice's points, the tets and everything after them, with the planar faces gridded
  // or not. tag qualifies the attempt's stage names ("plain lattice"), and its --keep files are
  // named after it.
  const bool may_retry = opt.stop_after == StopAfter::Conformal && opt.grid_planar_faces && opt.lattice_retry;
  const Surface prepared = may_retry ? surface : Surface{};  // what the plain lattice starts from
  // Its report entries (retries, layer attempts) go into own; it returns the faces gridded and
  // the converted mesh's worst element (-1 before conversion).
  struct Built {
    std::size_t gridded_faces = 0;
    double worst = -1;
  };
  const auto build = [&](bool face_grid, const std::string& tag, nlohmann::json& own) {
    const auto kept = [&](const std::string& file) { return tag.empty() ? file : infixed(file, "plain"); };
    Built built;
    std::size_t& gridded_faces = built.gridded_faces;
    std::vector<Vec3> points;
    run.stage("place points", tag, [&](StageRecord& rec) {
      PointOptions po;
      po.spacing = 2 * H;
      po.layers = opt.boundary_layers;
      po.progress = run.fraction();
      // Gridded faces want the lattice's planes on them (a hair inside, so that the plane's points
      // go): the cells against them are then cubes. Without the grid, half a cell keeps the
      // plane's points clear of the isotropic triangles.
      const double gap = face_grid ? 0.02 : po.surface_separation;
      po.lattice = surface_lattice(surface, po.spacing, gap * po.spacing, po.align_grid);
      PlanarGridReport gr;
      if (face_grid) {
        grid_planar_faces(surface, *po.lattice, {}, &gr);
        gridded_faces = gr.faces;
        // No face to put the planes on (organic parts): the plain lattice.
        if (gr.faces == 0) po.lattice = surface_lattice(surface, po.spacing, po.surface_separation * po.spacing, po.align_grid);
      }
      PointReport pr;
      points = place_points(surface, po, &pr);
      rec.stats = pr.to_json();
      rec.stats["planar_faces"] = gr.to_json();
      if (gr.faces == 0) return fmt::format("{} interior points", thousands(points.size()));
      return fmt::format("{} interior points; {} planar faces ({:.0f}% of the area) on the lattice", thousands(points.size()),
                         gr.faces, 100 * gr.area_fraction);
    });
    run.keep(kept("surface.stl"), surface);

    run.stage("tetrahedralize", tag, [&](StageRecord& rec) {
      TetgenReport tr;
      mesh = tetrahedralize(surface, points, voids, opt.tetgen, &tr);
      rec.stats = tetgen_json(tr);
      if (opt.stop_after != StopAfter::Tets) {
        // Slivers flat on the surface would spoil what the conversion makes of them; the fit puts
        // the new boundary back onto the input.
        PeelReport pr;
        peel_boundary_slivers(mesh, 0.1, 60, &pr);
        rec.stats["peeled_slivers"] = pr.peeled;
        rec.stats["peeled_volume"] = pr.volume_removed;
      }
      run.summarize(mesh);
      return count_line(mesh);
    });
    run.keep(kept("tets.vtu"), mesh);

    // Recombination and conversion. The conversion refuses hexes its templates cannot fill without
    // inverting; then recombination is redone stricter (better hexes, then prisms only, then no
    // recombination: tets alone always convert), so the user always gets a mesh, and the report
    // says what was given up.
    if (opt.stop_after != StopAfter::Tets) {
      const Mesh tets = std::move(mesh);
      struct Attempt {
        double min_sj;
        bool hexes, prisms;
        const char* what;
      };
      const double sj = opt.hex_min_scaled_jacobian;
      std::vector<Attempt> attempts{{sj, true, true, ""}};
      if (opt.stop_after == StopAfter::Conformal) {
        for (double s2 : {0.5, 0.7})
          if (s2 > sj) attempts.push_back({s2, true, true, "better hexes"});
        attempts.push_back({std::max(sj, 0.5), false, true, "prisms only"});
        attempts.push_back({sj, false, false, "tets only"});
      }
      for (std::size_t i = 0; i < attempts.size(); ++i) {
        const Attempt& at = attempts[i];
        const std::string qualifier = i == 0 ? tag : qualified(tag, fmt::format("retry: {}", at.what));
        if (i > 0) run.add_stages(2);  // recombine and convert again
        run.stage("recombine", qualifier, [&](StageRecord& rec) {
          RecombineOptions ro;
          ro.min_scaled_jacobian = at.min_sj;
          ro.among_tets_min_scaled_jacobian = opt.among_tets_min_scaled_jacobian;
          ro.make_hexes = at.hexes;
          ro.make_prisms = at.prisms;
          ro.progress = run.named_fraction();
          RecombineReport rr;
          mesh = recombine(tets, ro, &rr);
          rec.stats = recombine_json(rr);
          rec.stats["min_scaled_jacobian"] = at.min_sj;
          run.summarize(mesh);
          return count_line(mesh);
        });
        run.keep(kept("hexdom.vtu"), mesh);
        if (opt.stop_after != StopAfter::Conformal) break;
        try {
          run.stage("convert", qualifier, [&](StageRecord& rec) {
            ConvertOptions co;
            co.threads = opt.threads;
            co.verify = false;  // below, alongside the fit
            co.progress = run.named_fraction();
            ConvertReport cr;
            mesh = convert_mesh(mesh, co, &cr);
            rec.stats = cr.to_json();
            run.summarize(mesh);
            return count_line(mesh);
          });
          unfitted = mesh;
          // The conversion's own check, alongside the fit (on the core its serial parts leave idle): a
          // refusal is the conversion's (caught below: the recombination is redone stricter), known
          // after the fit.
          std::future<void> conversion_verified =
              std::async(std::launch::async, [&converted = *unfitted] { verify_conversion(converted); });
          run.stage("fit boundary", tag, [&](StageRecord& rec) {
            FitOptions fo;
            fo.feature_angle_deg = opt.feature_angle_deg;
            fo.input_search = joined().input_search.get();
            FitReport fr;
            fit_boundary(mesh, input, fo, &fr);
            rec.stats = fr.to_json();
            run.summarize(mesh);
            return fmt::format("{} boundary nodes on the input surface ({} moves taken back), min scaled Jacobian {:.3g}",
                               thousands(fr.boundary_nodes - fr.taken_back), thousands(fr.taken_back), fr.min_sj_after);
          });
          conversion_verified.get();
          // The boundary layer and the flips; laid again at other thicknesses while the worst
          // element is below the target (the worst tets sit where the layer leaves elements out,
          // in wedges as thin as the layer), and the best mesh is kept. The fitted mesh to lay it
          // again on is unlayered when the layer was taken, else this (so no copy is made for the
          // runs that need no retry).
          std::optional<Mesh> refused_base;
          const auto lay_and_flip = [&](double thickness, const std::string& qualifier) {
            if (thickness > 0) {
              run.stage("pillow boundary", qualifier, [&](StageRecord& rec) {
                PillowOptions po;
                po.thickness = thickness;
                PillowReport pr;
                unlayered = mesh;
                try {
                  pillow_boundary(mesh, po, &pr);
                } catch (const Error& e) {
                  // pillow_boundary leaves the mesh as it was: the mesh without the layer goes on.
                  refused_base = std::move(unlayered);
                  unlayered.reset();
                  rec.stats["dropped"] = e.what();
                  run.note(std::string("no boundary layer: ") + e.what());
                  return std::string("no layer");
                }
                rec.stats = pr.to_json();
                run.summarize(mesh);
                return fmt::format("{} hexes and {} prisms along the boundary ({} elements left out), min scaled Jacobian {:.3g}",
                                   thousands(pr.hexes), thousands(pr.prisms), thousands(pr.left_out), pr.min_sj_after);
              });
            }
            if (opt.flip_tets) {
              run.stage("flip tets", qualifier, [&](StageRecord& rec) {
                FlipOptions fo;
                fo.progress = run.fraction();
                fo.collapse = opt.collapse_edges;
                if (!opt.joint_moves) fo.joint_target = 0;
                fo.slide_boundary = opt.slide_boundary;
                fo.split = opt.split_edges;
                if (!opt.peel_slivers) fo.peel_below = 0;
                if (!opt.boundary_edge_removal) fo.boundary_max_turn_deg = 0;
                fo.rounds = opt.flip_rounds;
                fo.max_boundary_move = opt.collapse_boundary_move * H;
                fo.feature_angle_deg = opt.feature_angle_deg;
                fo.input = &input;
                fo.input_search = joined().input_search.get();
                const FlipReport fr = flip_and_smooth_tets(mesh, fo);
                rec.stats = fr.to_json();
                run.summarize(mesh);
                return fmt::format("{} edge removals ({} on the boundary), {} face flips, {} edges contracted ({} on the boundary), {} split, {}worst tet {:.3g} -> {:.3g}",
                                   thousands(fr.edge_removals + fr.boundary_edge_removals), thousands(fr.boundary_edge_removals),
                                   thousands(fr.flips23), thousands(fr.collapses),
                                   thousands(fr.boundary_collapses), thousands(fr.splits),
                                   fr.peeled ? fmt::format("{} boundary slivers peeled, ", thousands(fr.peeled)) : std::string(),
                                   fr.min_before, fr.min_after);
              });
            }
          };
          lay_and_flip(opt.pillow_thickness, tag);
          double worst = min_element_quality(mesh);
          nlohmann::json layers = nlohmann::json::array({{{"thickness", opt.pillow_thickness}, {"min_scaled_jacobian", worst}}});
          double chosen = opt.pillow_thickness;
          for (const double t : opt.layer_thicknesses_to_retry) {
            if (opt.pillow_thickness <= 0 || worst >= opt.layer_retry_below) break;
            std::optional<Mesh> kept_unlayered = std::move(unlayered);
            Mesh kept = std::exchange(mesh, kept_unlayered ? *kept_unlayered : *refused_base);
            run.add_stages(opt.flip_tets ? 2 : 1);
            lay_and_flip(t, qualified(tag, fmt::format("layer {:g}", t)));
            const double w = min_element_quality(mesh);
            layers.push_back({{"thickness", t}, {"min_scaled_jacobian", w}});
            const bool layer_matters = std::abs(w - worst) >= 0.001;
            if (w > worst) {
              worst = w;
              chosen = t;
            } else {
              mesh = std::move(kept);
              unlayered = std::move(kept_unlayered);
            }
            if (!layer_matters) break;  // the worst element is not the layer's: other thicknesses won't help
          }
          if (layers.size() > 1) {
            own["layer_attempts"] = layers;
            own["layer_thickness"] = chosen;
            run.note(fmt::format("boundary layer laid {} times, kept thickness {:g} (worst element {:.3g})", layers.size(), chosen, worst));
          }
          run.keep(kept("conformal.vtu"), mesh);
          built.worst = worst;
          break;
        } catch (const Error& e) {
          // The conversion's input is ours, not the user's: its refusal of even the tets alone
          // is an internal error, not bad input.
          if (i + 1 == attempts.size() && e.kind() == ErrorKind::BadInput)
            throw Error(ErrorKind::Internal,
                        "the conversion refused every recombination of the tet mesh, the tets alone too: " + e.problem(),
                        e.where(), "this is a bug in hexconform; please report it with the input (another --size may avoid it)");
          if (i + 1 == attempts.size()) throw;
          own["retries"].push_back({{"attempt", i + 1}, {"error", e.what()}});
          run.note(std::string("conversion refused this recombination: ") + e.what());
        }
      }
    }
    return built;
  };
  nlohmann::json own;  // the kept attempt's report entries
  const Built first_built = build(opt.grid_planar_faces, "", own);
  const std::size_t gridded = first_built.gridded_faces;
  // The face grid gives more hexes against the planar faces, but on some parts worse elements
  // where its grid meets their outline: when its mesh's worst element is short of the target,
  // the plain lattice is tried too and the mesh whose worst element is better is kept (on a tie,
  // the one with fewer element types short of it).
  std::optional<CheckReport> prechecked;  // the kept mesh's check, when it was made here
  std::vector<ElementFace> prechecked_boundary;
  if (may_retry && gridded > 0) {
    // The mesh that passes the check is the one compared: the layer or the fit may break it.
    Settled first_settled = settled_worst(mesh, first_built.worst, unlayered, unfitted, opt.layer_retry_below);
    const double worst = first_settled.worst;
    if (worst >= opt.layer_retry_below) {
      prechecked = std::move(first_settled.check);
      prechecked_boundary = std::move(first_settled.boundary);
    } else {
      Mesh first = std::move(mesh);
      std::optional<Mesh> first_unfitted = std::exchange(unfitted, std::nullopt);
      std::optional<Mesh> first_unlayered = std::exchange(unlayered, std::nullopt);
      Surface first_surface = std::exchange(surface, prepared);
      nlohmann::json first_own = std::exchange(own, nlohmann::json{});
      run.add_stages(attempt_stage_count(opt));
      run.note((worst < 0 ? std::string("the face grid's mesh fails the check")
                          : fmt::format("the face grid's worst element{} is {:.3g}, short of {:g}",
                                        first_settled.fallback.empty() ? "" : " (" + first_settled.fallback + ")", worst,
                                        opt.layer_retry_below)) +
               ": building again on the plain lattice");
      Settled plain_settled;  // worst -1 if the plain lattice fails
      std::string failed;
      try {
        const Built plain_built = build(false, "plain lattice", own);
        plain_settled = settled_worst(mesh, plain_built.worst, unlayered, unfitted, opt.layer_retry_below);
      } catch (const Error& e) {  // the face grid's mesh is valid: it stands
        failed = e.what();
        run.note("the plain lattice failed, the face grid's mesh is kept: " + failed);
      }
      const double w = plain_settled.worst;
      const bool plain = failed.empty() && plain_settled.better_than(first_settled);
      report["lattice_attempts"] = {
          {{"face_grid", true}, {"min_scaled_jacobian", worst}, {"types_below_target", first_settled.types_below}, {"kept", !plain}},
          {{"face_grid", false}, {"min_scaled_jacobian", w}, {"types_below_target", plain_settled.types_below}, {"kept", plain}}};
      if (!failed.empty()) report["lattice_attempts"][1]["error"] = failed;
      // Which mesh stood for an attempt whose final mesh failed the check.
      if (!first_settled.fallback.empty()) report["lattice_attempts"][0]["fallback"] = first_settled.fallback;
      if (!plain_settled.fallback.empty()) report["lattice_attempts"][1]["fallback"] = plain_settled.fallback;
      Settled& kept = plain ? plain_settled : first_settled;
      prechecked = std::move(kept.check);
      prechecked_boundary = std::move(kept.boundary);
      if (!plain) {
        mesh = std::move(first);
        unfitted = std::move(first_unfitted);
        unlayered = std::move(first_unlayered);
        surface = std::move(first_surface);
        own = std::move(first_own);
      }
      if (plain && !opt.keep_dir.empty()) {
        // The kept attempt's stages under the usual names, the other's beside them.
        for (const char* file : {"surface.stl", "tets.vtu", "hexdom.vtu", "conformal.vtu"}) {
          const std::filesystem::path mine = opt.keep_dir / file, other = opt.keep_dir / infixed(file, "plain");
          std::error_code ec;
          if (std::filesystem::exists(mine, ec)) std::filesystem::rename(mine, opt.keep_dir / infixed(file, "face-grid"), ec);
          if (std::filesystem::exists(other, ec)) std::filesystem::rename(other, mine, ec);
        }
      }
      if (failed.empty())
        run.note(fmt::format("the face grid's worst element is {:.3g} ({} below {:g}), the plain lattice's {:.3g} ({} below it): kept the {}",
                             worst, types_are(first_settled.types_below), opt.layer_retry_below, w,
                             types_are(plain_settled.types_below), plain ? "plain lattice" : "face grid"));
    }
  }
  if (own.is_object()) report.update(own);
  report["face_grid"] = !report.contains("lattice_attempts") ? gridded > 0 : report["lattice_attempts"][0]["kept"].get<bool>();

  // The check decides whether the mesh may be written. The hex-dominant intermediate is
  // non-conformal by design: it must only be free of inverted elements and pyramids.
  joined();
  // The outputs are written while the mesh is checked, each into a pending file beside it that
  // only the write stage puts in place (a mesh the check refuses is never written). Should the
  // check replace the mesh, the pending files are dropped and the write stage writes afresh.
  std::vector<std::unique_ptr<PendingFile>> pending_outputs;
  for (const auto& out : outputs) pending_outputs.push_back(std::make_unique<PendingFile>(out));  // the folder must exist
  std::future<void> writing;  // declared after the files: it is waited for before they go
  const auto drop_pending_outputs = [&] {
    try {
      if (writing.valid()) writing.get();
    } catch (const std::exception&) {  // the mesh it wrote is not the one to write
    }
    pending_outputs.clear();
  };
  run.stage("check", [&](StageRecord& rec) {
    if (!pending_outputs.empty())
      writing = std::async(std::launch::async, [&pending_outputs, &m = std::as_const(mesh)] {
        for (const auto& p : pending_outputs) {
          try {
            write_mesh(p->path(), m);
          } catch (const Error& e) {  // named by the file the user asked for
            throw Error(e.kind(), e.problem(), Location{p->destination().string()}, e.hint());
          }
        }
      });
    // The check of a mesh, with its boundary faces for the distance below (not on the
    // hex-dominant mesh, whose distance is not measured).
    std::vector<ElementFace> boundary;
    const auto check_with_boundary = [&boundary, hexdom = opt.stop_after == StopAfter::HexDominant](const Mesh& m) {
      boundary.clear();
      CheckOptions co;
      if (!hexdom) co.boundary = &boundary;
      return check_mesh(m, co);
    };
    CheckReport cr;
    if (prechecked) {  // the lattice attempts checked the mesh; it has not changed since
      cr = std::move(*prechecked);
      boundary = std::move(prechecked_boundary);
    } else {
      cr = check_with_boundary(mesh);
    }
    if (!cr.passed() && (unlayered || unfitted)) drop_pending_outputs();
    if (!cr.passed() && unlayered) {
      // The boundary layer made the mesh fail (e.g. an inner copy of a node now lies in another
      // element's face): the mesh without it, if valid, is the one written.
      CheckReport without_layer = check_with_boundary(*unlayered);
      if (without_layer.passed()) {
        mesh = std::move(*unlayered);
        report["pillow_boundary_dropped"] = format_check_report(cr);
        run.note("the boundary layer broke the mesh; the mesh without it is used");
        cr = std::move(without_layer);
      }
    }
    if (!cr.passed() && unfitted) {
      // Moving boundary nodes onto the input made the mesh fail (e.g. a node now lies in a
      // neighbour's face): the unfitted mesh is valid (verify_conversion passed it alongside
      // the fit, else the recombination was redone), so it is the one written.
      mesh = std::move(*unfitted);
      report["fit_boundary_dropped"] = format_check_report(cr);
      run.note("fitting the boundary to the input broke the mesh; the unfitted mesh is used");
      cr = check_with_boundary(mesh);
    }
    // How faithful the boundary is: the input's samples against the mesh's boundary and back,
    // measured alongside the quality. Not on the non-conformal hex-dominant mesh, whose
    // unmatched inner faces are boundary faces to the check (its outer boundary is the
    // prepared surface, measured by that stage).
    std::future<SurfaceDistance> distance;
    if (cr.conformal() && !boundary.empty())
      distance = std::async(std::launch::async, [&input, &m = std::as_const(mesh), &boundary, H, search = joined().input_search.get()] {
        return hausdorff_distance(input, boundary_surface(m, boundary), kDistanceSpacing * H, search);
      });
    const QualityReport q = measure_quality(mesh);
    rec.stats = check_to_json(cr);
    report["quality"] = quality_to_json(q);
    // Against the input: what the user's STL encloses (after orientation repairs: a void facing
    // outward would add its volume), not the remeshed surface.
    const double vin = input_volume;
    report["volume"] = {{"mesh", q.total_volume}, {"surface", vin}, {"prepared_surface", enclosed_volume(surface)},
                        {"relative_difference", vin > 0 ? (q.total_volume - vin) / vin : 0.0}};
    report["check"] = rec.stats;
    const bool ok = opt.stop_after == StopAfter::HexDominant
                        ? cr.elements > 0 && cr.count(CheckRule::Inverted) == 0 && cr.count(CheckRule::Pyramid) == 0 &&
                              cr.count(CheckRule::NonmanifoldFace) == 0
                        : cr.passed();
    report["check"]["accepted"] = ok;
    if (!ok)
      throw Error(ErrorKind::Validation,
                  "the mesh fails the check, so it was not written:\n" + format_check_report(cr), {},
                  "this is a bug in hexconform; please report it with the input");
    const std::string checked = cr.conformal() ? "conformal, no inverted element" : "no inverted element (non-conformal by request)";
    std::string line = checked;
    if (distance.valid()) {
      const SurfaceDistance d = distance.get();
      const Vec3& far = d.farthest();
      report["boundary_distance"] = {{"input_to_mesh", d.a_to_b}, {"mesh_to_input", d.b_to_a}, {"max_over_size", d.max() / H},
                                     {"farthest", {far.x, far.y, far.z}}, {"sample_spacing", kDistanceSpacing * H}};
      const std::string where = fmt::format("the boundary is {:.2f} H ({:.3g}) from the input near ({:.4g}, {:.4g}, {:.4g})",
                                            d.max() / H, d.max(), far.x, far.y, far.z);
      const char* why = "features narrower than about 2H (thin walls, small steps, tips) are not followed at this size";
      if (opt.max_boundary_distance > 0 && d.max() > opt.max_boundary_distance * H) {
        report["check"]["accepted"] = false;
        throw Error(ErrorKind::Validation,
                    fmt::format("{}, more than --max-boundary-distance {:g} H, so the mesh was not written: {}", where,
                                opt.max_boundary_distance, why),
                    {}, "give a smaller --size, or a larger --max-boundary-distance");
      }
      if (d.max() > 0.5 * H) run.note(fmt::format("{}, more than H/2: {}; a smaller --size follows them closer", where, why));
      line = fmt::format("{}; boundary within {:.2f} H of the input", checked, d.max() / H);
    }
    const WorstElement w = worst_element(mesh, q);
    if (w.id < 0) return line;
    report["check"]["worst_element"] = {
        {"type", to_string(w.family)}, {"id", w.id}, {"scaled_jacobian", w.scaled_jacobian}, {"at", {w.at.x, w.at.y, w.at.z}}};
    const std::string worst = fmt::format("the worst element, {} {} ({:.3f}), is near ({:.4g}, {:.4g}, {:.4g})", to_string(w.family),
                                          w.id, w.scaled_jacobian, w.at.x, w.at.y, w.at.z);
    if (w.scaled_jacobian < opt.min_scaled_jacobian) {
      report["check"]["accepted"] = false;
      throw Error(ErrorKind::Validation,
                  fmt::format("{} below scaled Jacobian {:g} (--min-scaled-jacobian), so the mesh was not written; {}",
                              elements_are(count_below(mesh, opt.min_scaled_jacobian)), opt.min_scaled_jacobian, worst),
                  {},
                  "a smaller --size usually raises the worst element; or give a lower --min-scaled-jacobian");
    }
    if (opt.stop_after == StopAfter::Conformal && w.scaled_jacobian < 0.2)
      run.note(fmt::format("{} below scaled Jacobian 0.2; {}: a smaller --size usually raises it",
                           elements_are(count_below(mesh, 0.2)), worst));
    return line;
  });

  if (!outputs.empty()) {
    run.stage("write", [&](StageRecord& rec) {
      std::string names;
      rec.stats = nlohmann::json::array();
      if (writing.valid()) writing.get();
      for (std::size_t i = 0; i < outputs.size(); ++i) {
        const auto& out = outputs[i];
        if (pending_outputs.empty()) write_mesh(out, mesh);
        else pending_outputs[i]->commit();
        rec.stats.push_back({{"path", out.string()}, {"format", to_string(format_from_path(out))}});
        names += (names.empty() ? "" : ", ") + out.string();
      }
      return names;
    });
  }
  res.mesh = std::move(mesh);
  res.surface = std::move(surface);
  return res;
}

int stage_count(const PipelineOptions& opt, bool read, bool write) {
  return 2 + (read ? 1 : 0) + (write ? 1 : 0) + attempt_stage_count(opt);  // prepare, check
}

nlohmann::json stages_json(const std::vector<StageRecord>& stages) {
  nlohmann::json a = nlohmann::json::array();
  for (const auto& s : stages)
    a.push_back({{"name", s.name}, {"seconds", s.seconds}, {"peak_memory_mb", s.peak_memory_mb}, {"stats", s.stats}});
  return a;
}

PipelineResult run_reported(const std::optional<std::filesystem::path>& input_path, const Surface* surface_in,
                            const std::vector<std::filesystem::path>& outputs, const PipelineOptions& opt) {
  for (const auto& out : outputs) format_from_path(out);  // unknown extension: fail before the work
  Runner runner(opt, stage_count(opt, input_path.has_value(), !outputs.empty()));
  nlohmann::json report{{"program", "hexconform mesh"}, {"options", options_json(opt)}};
  if (input_path) report["input"] = input_path->string();
  for (const auto& out : outputs) report["outputs"].push_back(out.string());
  const auto finish = [&](const std::string& status, const std::string& error) {
    runner.summaries_done();
    report["status"] = status;
    if (!error.empty()) report["error"] = error;
    report["stages"] = stages_json(runner.stages());
    double total = 0;
    for (const auto& s : runner.stages()) total += s.seconds;
    report["total_seconds"] = total;
    report["peak_memory_mb"] = peak_memory_mb();
    if (!opt.report_path.empty()) write_report(opt.report_path, report);
  };
  try {
    Surface read;
    if (input_path) {
      runner.stage("read surface", [&](StageRecord& rec) {
        SurfaceReport sr;
        read = read_stl(*input_path, &sr);
        rec.stats = surface_read_json(sr);
        return fmt::format("{} triangles, {} vertices", thousands(read.triangles.size()), thousands(read.vertices.size()));
      });
      surface_in = &read;
    }
    PipelineResult res = run(*surface_in, outputs, opt, runner, report);
    finish("ok", {});
    res.stages = runner.stages();
    res.report = report;
    return res;
  } catch (const Error& e) {
    finish(e.kind() == ErrorKind::Validation ? "invalid" : (e.kind() == ErrorKind::BadInput ? "bad input" : "internal error"),
           e.what());
    // The surface checks know triangles, not the file: name it, so the user knows which input is meant.
    if (input_path && e.kind() == ErrorKind::BadInput && e.where().file.empty()) {
      Location w = e.where();
      w.file = input_path->string();
      throw Error(e.kind(), e.problem(), w, e.hint());
    }
    throw;
  } catch (const std::exception& e) {
    finish("internal error", e.what());
    throw;
  }
}

}  // namespace

PipelineResult mesh_stl(const std::filesystem::path& input, const std::vector<std::filesystem::path>& outputs,
                        const PipelineOptions& opt) {
  return run_reported(input, nullptr, outputs, opt);
}

PipelineResult mesh_surface(const Surface& surface, const PipelineOptions& opt) {
  return run_reported(std::nullopt, &surface, {}, opt);
}

}  // namespace hc
