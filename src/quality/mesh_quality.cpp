#include "quality/mesh_quality.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <numbers>

#include "mesh/element_tables.h"
#include "mesh/geometry.h"
#include "mesh/validate_references.h"
#include "util/parallel_chunks.h"

namespace hc {

ElemFamily family_of(ElemType t) {
  switch (linear_type(t)) {
    case ElemType::Hex8: return ElemFamily::Hex;
    case ElemType::Prism6: return ElemFamily::Prism;
    case ElemType::Pyramid5: return ElemFamily::Pyramid;
    default: return ElemFamily::Tet;
  }
}

const char* to_string(ElemFamily f) {
  switch (f) {
    case ElemFamily::Hex: return "hex";
    case ElemFamily::Prism: return "prism";
    case ElemFamily::Tet: return "tet";
    case ElemFamily::Pyramid: return "pyramid";
  }
  return "?";
}

double tet_radius_ratio(const Vec3& p0, const Vec3& p1, const Vec3& p2, const Vec3& p3) {
  const Vec3 a = p1 - p0, b = p2 - p0, c = p3 - p0;
  const double t = triple(a, b, c);  // 6 x signed volume
  if (t == 0) return std::numeric_limits<double>::infinity();
  // Circumcentre offset from p0 is n / (2 t), so R = |n| / (2|t|); inradius r = 3V / S = |t| / (2 S).
  const Vec3 n = norm2(a) * cross(b, c) + norm2(b) * cross(c, a) + norm2(c) * cross(a, b);
  // R / (3 r) = |n| S / (3 t^2) with S = sum of the face areas |f_i| / 2. Taking each
  // sqrt(|n|^2 |f_i|^2) as one root keeps integer-coordinate cases exact (the regular tet gives 1).
  const double n2 = norm2(n);
  double sum = 0;
  for (const Vec3& f : {cross(a, b), cross(b, c), cross(c, a), cross(b - a, c - a)}) sum += std::sqrt(n2 * norm2(f));
  return sum / (6.0 * t * t);
}

static double angle_deg(const Vec3& u, const Vec3& v) {
  // atan2 keeps small angles accurate where acos of a dot product would not.
  return std::atan2(norm(cross(u, v)), dot(u, v)) * (180.0 / std::numbers::pi);
}

double quad_warp_deg(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d) {
  // Diagonal a-c splits into (a,b,c), (a,c,d); diagonal b-d into (b,c,d), (b,d,a).
  const double w02 = angle_deg(cross(b - a, c - a), cross(c - a, d - a));
  const double w13 = angle_deg(cross(c - b, d - b), cross(d - b, a - b));
  return std::max(w02, w13);
}

double edge_aspect_ratio(ElemType t, std::span<const std::int32_t> nodes, std::span<const Vec3> xyz) {
  double lo = std::numeric_limits<double>::infinity(), hi = 0;
  for (const auto& e : element_table(t).edges) {
    const double l = norm2(xyz[static_cast<std::size_t>(nodes[e[0]])] - xyz[static_cast<std::size_t>(nodes[e[1]])]);
    lo = std::min(lo, l);
    hi = std::max(hi, l);
  }
  if (!(lo > 0)) return std::numeric_limits<double>::infinity();
  return std::sqrt(hi / lo);
}

namespace {

struct FamilyAcc {
  std::size_t count = 0, quadratic = 0;
  double volume = 0;
  double sj_min = std::numeric_limits<double>::infinity(), sj_sum = 0;
  std::int64_t sj_elem = -1;
  std::array<std::size_t, kJacobianBins> hist{};
  double asp_max = -1, asp_sum = 0;
  std::int64_t asp_elem = -1;
};

struct Acc {
  std::array<FamilyAcc, kNumFamilies> fam{};
  std::size_t tets = 0;
  double rr_max = -1, rr_sum = 0;
  std::int64_t rr_elem = -1;
  std::size_t quads = 0;
  double warp_max = -1;
  std::int64_t warp_elem = -1;
  int warp_face = -1;

  // Merging in chunk order with strict comparisons keeps the lowest element id on ties.
  void merge(const Acc& o) {
    for (int f = 0; f < kNumFamilies; ++f) {
      FamilyAcc& a = fam[f];
      const FamilyAcc& b = o.fam[f];
      a.count += b.count;
      a.quadratic += b.quadratic;
      a.volume += b.volume;
      a.sj_sum += b.sj_sum;
      if (b.sj_min < a.sj_min) a.sj_min = b.sj_min, a.sj_elem = b.sj_elem;
      for (int k = 0; k < kJacobianBins; ++k) a.hist[k] += b.hist[k];
      a.asp_sum += b.asp_sum;
      if (b.asp_max > a.asp_max) a.asp_max = b.asp_max, a.asp_elem = b.asp_elem;
    }
    tets += o.tets;
    rr_sum += o.rr_sum;
    if (o.rr_max > rr_max) rr_max = o.rr_max, rr_elem = o.rr_elem;
    quads += o.quads;
    if (o.warp_max > warp_max) warp_max = o.warp_max, warp_elem = o.warp_elem, warp_face = o.warp_face;
  }
};

int jacobian_bin(double sj) {
  if (!(sj > 0)) return 0;
  const int k = static_cast<int>(std::ceil(sj * 10.0));
  return std::clamp(k, 1, kJacobianBins - 1);
}

struct Task {
  std::uint32_t block;
  std::size_t begin, end, global_offset;
};

}  // namespace

QualityReport measure_quality(const Mesh& m, QualityScope scope) {
  const bool full = scope == QualityScope::Full;
  validate_references(m);
  constexpr std::size_t kChunk = 8192;
  std::vector<Task> tasks;
  std::size_t offset = 0;
  for (std::uint32_t b = 0; b < m.blocks.size(); ++b) {
    const std::size_t n = m.blocks[b].size();
    for (std::size_t s = 0; s < n; s += kChunk) tasks.push_back({b, s, std::min(n, s + kChunk), offset + s});
    offset += n;
  }
  std::vector<Acc> acc(tasks.size());
  const std::span<const Vec3> xyz(m.nodes);

  parallel_chunks(tasks.size(), 1, [&](std::size_t ti, std::size_t, std::size_t) {
    const Task& task = tasks[ti];
    const ElementBlock& blk = m.blocks[task.block];
    const ElemType t = blk.type;
    const ElemFamily fam = family_of(t);
    const auto& table = element_table(t);
    Acc& a = acc[ti];
    FamilyAcc& fa = a.fam[static_cast<int>(fam)];
    for (std::size_t i = task.begin; i < task.end; ++i) {
      const auto id = static_cast<std::int64_t>(task.global_offset + (i - task.begin));
      const auto nodes = blk.element(i);
      ++fa.count;
      if (is_quadratic(t)) ++fa.quadratic;
      fa.volume += element_volume(t, nodes, xyz);
      const double sj = min_scaled_jacobian(t, nodes, xyz);
      fa.sj_sum += sj;
      if (sj < fa.sj_min) fa.sj_min = sj, fa.sj_elem = id;
      ++fa.hist[jacobian_bin(sj)];
      if (!full) continue;
      const double asp = edge_aspect_ratio(t, nodes, xyz);
      fa.asp_sum += asp;
      if (asp > fa.asp_max) fa.asp_max = asp, fa.asp_elem = id;
      auto P = [&](int k) -> const Vec3& { return xyz[static_cast<std::size_t>(nodes[k])]; };
      if (fam == ElemFamily::Tet) {
        const double rr = tet_radius_ratio(P(0), P(1), P(2), P(3));
        ++a.tets;
        a.rr_sum += rr;
        if (rr > a.rr_max) a.rr_max = rr, a.rr_elem = id;
      }
      for (std::size_t f = 0; f < table.faces.size(); ++f) {
        const LocalFace& lf = table.faces[f];
        if (lf.size != 4) continue;
        const double w = quad_warp_deg(P(lf.v[0]), P(lf.v[1]), P(lf.v[2]), P(lf.v[3]));
        ++a.quads;
        if (w > a.warp_max) a.warp_max = w, a.warp_elem = id, a.warp_face = static_cast<int>(f);
      }
    }
  });

  Acc total;
  for (const Acc& a : acc) total.merge(a);

  QualityReport r;
  r.nodes = m.nodes.size();
  r.elements = m.num_elements();
  for (const auto& f : total.fam) r.total_volume += f.volume;
  for (int k = 0; k < kNumFamilies; ++k) {
    const FamilyAcc& a = total.fam[k];
    FamilyQuality& q = r.families[k];
    q.family = static_cast<ElemFamily>(k);
    q.count = a.count;
    q.quadratic = a.quadratic;
    q.volume = a.volume;
    q.volume_ratio = r.total_volume > 0 ? a.volume / r.total_volume : 0.0;
    q.jacobian_histogram = a.hist;
    if (a.count > 0) {
      q.min_scaled_jacobian = a.sj_min;
      q.mean_scaled_jacobian = a.sj_sum / static_cast<double>(a.count);
      q.worst_jacobian_element = a.sj_elem;
    }
    if (a.count > 0 && full) {
      q.max_aspect_ratio = a.asp_max;
      q.mean_aspect_ratio = a.asp_sum / static_cast<double>(a.count);
      q.worst_aspect_element = a.asp_elem;
    }
  }
  r.tets = total.tets;
  if (total.tets > 0) {
    r.max_radius_ratio = total.rr_max;
    r.mean_radius_ratio = total.rr_sum / static_cast<double>(total.tets);
    r.worst_radius_element = total.rr_elem;
  }
  r.quad_faces = total.quads;
  if (total.quads > 0) {
    r.max_quad_warp_deg = total.warp_max;
    r.worst_warp_element = total.warp_elem;
    r.worst_warp_local_face = total.warp_face;
  }
  return r;
}

namespace {

constexpr ElemFamily kOrder[] = {ElemFamily::Hex, ElemFamily::Prism, ElemFamily::Tet, ElemFamily::Pyramid};

std::string num(double v, int prec) {
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  if (std::isnan(v)) return "nan";
  return fmt::format("{:.{}f}", v, prec);
}

nlohmann::json jnum(double v) {
  if (!std::isfinite(v)) return nullptr;
  return v;
}

nlohmann::json jid(std::int64_t id) {
  if (id < 0) return nullptr;
  return id;
}

}  // namespace

std::string format_quality_table(const QualityReport& r, const std::string& title) {
  std::string s;
  const std::string name = title.empty() ? std::string("mesh") : title;
  const int w = std::max<int>(8, static_cast<int>(name.size()));
  // Two header lines like Table 1: groups, then the element family under each group.
  s += fmt::format("{:<{}} {:>9} | {:^35} | {:^27} | {:^27} | {:>9} | {:>9}\n", "", w, "", "# element",
                   "volume ratio (%)", "min scaled Jacobian", "max tet", "max quad");
  s += fmt::format("{:<{}} {:>9} |", "", w, "# node");
  for (auto f : kOrder) s += fmt::format(" {:>8}", to_string(f));
  s += " |";
  for (auto f : kOrder) s += fmt::format(" {:>6}", f == ElemFamily::Pyramid ? "pyr" : to_string(f));
  s += " |";
  for (auto f : kOrder) s += fmt::format(" {:>6}", f == ElemFamily::Pyramid ? "pyr" : to_string(f));
  s += fmt::format(" | {:>9} | {:>9}\n", "rad.ratio", "warp");
  s += fmt::format("{:<{}} {:>9} |", name, w, r.nodes);
  for (auto f : kOrder) s += fmt::format(" {:>8}", r.family(f).count);
  s += " |";
  for (auto f : kOrder)
    s += fmt::format(" {:>6}", r.family(f).count ? num(100.0 * r.family(f).volume_ratio, 1) : "-");
  s += " |";
  for (auto f : kOrder)
    s += fmt::format(" {:>6}", r.family(f).count ? num(r.family(f).min_scaled_jacobian, 3) : "-");
  s += fmt::format(" | {:>9} | {:>9}\n", r.tets ? num(r.max_radius_ratio, 2) : "-",
                   r.quad_faces ? num(r.max_quad_warp_deg, 1) + " deg" : "-");
  s += "\n";
  s += fmt::format("{} nodes, {} elements, volume {:.6g}\n", r.nodes, r.elements, r.total_volume);
  for (auto f : kOrder) {
    const FamilyQuality& q = r.family(f);
    if (q.count == 0) continue;
    s += fmt::format("{:<8} {} elements", to_string(f), q.count);
    if (q.quadratic) s += fmt::format(" ({} quadratic)", q.quadratic);
    s += fmt::format(", volume {:.6g} ({}%)\n", q.volume, num(100.0 * q.volume_ratio, 2));
    s += fmt::format("         scaled Jacobian min {} (element {}), mean {}\n", num(q.min_scaled_jacobian, 4),
                     q.worst_jacobian_element, num(q.mean_scaled_jacobian, 4));
    s += fmt::format("         edge aspect ratio max {} (element {}), mean {}\n", num(q.max_aspect_ratio, 3),
                     q.worst_aspect_element, num(q.mean_aspect_ratio, 3));
    s += "         scaled Jacobian histogram: <=0:" + std::to_string(q.jacobian_histogram[0]);
    for (int k = 1; k < kJacobianBins; ++k)
      s += fmt::format("  {:.1f}-{:.1f}:{}", (k - 1) / 10.0, k / 10.0, q.jacobian_histogram[k]);
    s += "\n";
  }
  if (r.tets)
    s += fmt::format("tet radius ratio R/(3r) (1 = regular): max {} (element {}), mean {}\n",
                     num(r.max_radius_ratio, 3), r.worst_radius_element, num(r.mean_radius_ratio, 3));
  if (r.quad_faces)
    s += fmt::format("quad face warp: max {} deg (element {} face S{}) over {} element quad faces\n",
                     num(r.max_quad_warp_deg, 2), r.worst_warp_element, r.worst_warp_local_face + 1,
                     r.quad_faces);
  return s;
}

nlohmann::json quality_to_json(const QualityReport& r) {
  nlohmann::json j;
  j["nodes"] = r.nodes;
  j["elements"] = r.elements;
  j["volume"] = jnum(r.total_volume);
  nlohmann::json fams = nlohmann::json::object();
  for (auto f : kOrder) {
    const FamilyQuality& q = r.family(f);
    nlohmann::json o;
    o["count"] = q.count;
    o["quadratic"] = q.quadratic;
    o["volume"] = jnum(q.volume);
    o["volume_ratio"] = jnum(q.volume_ratio);
    if (q.count) {
      o["min_scaled_jacobian"] = jnum(q.min_scaled_jacobian);
      o["mean_scaled_jacobian"] = jnum(q.mean_scaled_jacobian);
      o["worst_jacobian_element"] = jid(q.worst_jacobian_element);
      o["max_aspect_ratio"] = jnum(q.max_aspect_ratio);
      o["mean_aspect_ratio"] = jnum(q.mean_aspect_ratio);
      o["worst_aspect_element"] = jid(q.worst_aspect_element);
    } else {
      for (const char* k : {"min_scaled_jacobian", "mean_scaled_jacobian", "worst_jacobian_element",
                            "max_aspect_ratio", "mean_aspect_ratio", "worst_aspect_element"})
        o[k] = nullptr;
    }
    o["scaled_jacobian_histogram"] = q.jacobian_histogram;
    fams[to_string(f)] = std::move(o);
  }
  j["families"] = std::move(fams);
  j["scaled_jacobian_histogram_bins"] = "[<=0, (0,0.1], (0.1,0.2], ..., (0.9,1]]";
  j["tet_radius_ratio"] = {{"convention", "circumradius / (3 * inradius), 1 = regular tet"},
                           {"count", r.tets},
                           {"max", r.tets ? jnum(r.max_radius_ratio) : nlohmann::json(nullptr)},
                           {"mean", r.tets ? jnum(r.mean_radius_ratio) : nlohmann::json(nullptr)},
                           {"worst_element", jid(r.worst_radius_element)}};
  j["quad_warp_deg"] = {{"quad_faces", r.quad_faces},
                        {"max", r.quad_faces ? jnum(r.max_quad_warp_deg) : nlohmann::json(nullptr)},
                        {"worst_element", jid(r.worst_warp_element)},
                        {"worst_local_face", r.worst_warp_local_face >= 0
                                                 ? nlohmann::json(r.worst_warp_local_face)
                                                 : nlohmann::json(nullptr)}};
  return j;
}

}  // namespace hc
