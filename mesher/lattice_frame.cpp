#include "mesher/lattice_frame.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>
#include <vector>

namespace hc {

namespace {

struct Normals {
  std::vector<Vec3> n;
  std::vector<double> area;
  std::vector<Vec3> centroid;
  double total = 0;
};

Normals triangle_normals(const Surface& s) {
  Normals r;
  r.n.reserve(s.triangles.size());
  r.area.reserve(s.triangles.size());
  for (const auto& t : s.triangles) {
    const Vec3 a = s.vertices[static_cast<std::size_t>(t[0])], b = s.vertices[static_cast<std::size_t>(t[1])],
               c = s.vertices[static_cast<std::size_t>(t[2])];
    const Vec3 x = cross(b - a, c - a);
    const double l = norm(x);
    if (!(l > 0)) continue;
    r.n.push_back(x / l);
    r.area.push_back(0.5 * l);
    r.centroid.push_back((a + b + c) / 3);
    r.total += 0.5 * l;
  }
  return r;
}

double alignment(const Normals& nm, const Frame& f) {
  if (!(nm.total > 0)) return 1;
  double s = 0;
  for (std::size_t i = 0; i < nm.n.size(); ++i) {
    double q = 0;
    for (const Vec3& e : f) {
      const double d = dot(nm.n[i], e);
      q += d * d * d * d;
    }
    s += nm.area[i] * q;
  }
  return s / nm.total;
}

// Rotation of the frame by angle a about its own axis k.
Frame rotated(const Frame& f, int k, double a) {
  const Vec3& u = f[static_cast<std::size_t>((k + 1) % 3)];
  const Vec3& v = f[static_cast<std::size_t>((k + 2) % 3)];
  Frame g = f;
  g[static_cast<std::size_t>((k + 1) % 3)] = normalized(u * std::cos(a) + v * std::sin(a));
  g[static_cast<std::size_t>((k + 2) % 3)] = normalized(v * std::cos(a) - u * std::sin(a));
  return g;
}

// Hill climbing by rotations about the frame's axes, halving the step down to a tenth of a degree.
Frame refine(const Normals& nm, Frame f, double& score) {
  score = alignment(nm, f);
  for (double step = 8.0; step >= 0.1; step *= 0.5) {
    bool improved = true;
    for (int round = 0; improved && round < 20; ++round) {
      improved = false;
      for (int k = 0; k < 3; ++k)
        for (double sgn : {-1.0, 1.0}) {
          const Frame g = rotated(f, k, sgn * step * std::numbers::pi / 180);
          const double sg = alignment(nm, g);
          if (sg > score + 1e-12) {
            f = g;
            score = sg;
            improved = true;
          }
        }
    }
  }
  return f;
}

}  // namespace

double frame_alignment(const Surface& s, const Frame& f) { return alignment(triangle_normals(s), f); }

Frame lattice_frame(const Surface& s) {
  // Alignment gain (of 1) below which the simpler frame is kept: measured on the samples, smaller
  // gains change the hex ratio by less than the lattice's phase does.
  constexpr double kClearlyBetter = 0.02;
  const Normals nm = triangle_normals(s);
  const Frame identity{Vec3{1, 0, 0}, Vec3{0, 1, 0}, Vec3{0, 0, 1}};
  // Dominant normal directions (up to sign): area per cell of a coarse direction grid.
  std::map<std::array<int, 3>, std::pair<Vec3, double>> bins;
  for (std::size_t i = 0; i < nm.n.size(); ++i) {
    Vec3 n = nm.n[i];
    const int big = std::abs(n.x) >= std::abs(n.y) ? (std::abs(n.x) >= std::abs(n.z) ? 0 : 2) : (std::abs(n.y) >= std::abs(n.z) ? 1 : 2);
    if (n[big] < 0) n = -n;
    const std::array<int, 3> key{static_cast<int>(std::lround(n.x * 8)), static_cast<int>(std::lround(n.y * 8)),
                                 static_cast<int>(std::lround(n.z * 8))};
    auto& b = bins[key];
    b.first += n * nm.area[i];
    b.second += nm.area[i];
  }
  std::vector<std::pair<double, Vec3>> dirs;
  for (const auto& [k, b] : bins) dirs.emplace_back(b.second, normalized(b.first));
  std::sort(dirs.begin(), dirs.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
  if (dirs.size() > 6) dirs.resize(6);

  // The exact frames (the coordinate axes, those spanned by two dominant directions) keep planar
  // faces on lattice planes; a refined frame is taken only when it is clearly better, since a
  // fraction of a degree off a planar face costs more cells than curved faces gain.
  Frame best = identity;
  double best_score = alignment(nm, identity);
  std::vector<Frame> exact;
  for (std::size_t i = 0; i < dirs.size(); ++i)
    for (std::size_t j = 0; j < dirs.size(); ++j) {
      if (i == j) continue;
      const Vec3 a = dirs[i].second;
      const Vec3 b = dirs[j].second - a * dot(dirs[j].second, a);
      if (norm(b) < 0.5) continue;  // not far enough from a to fix the second axis
      const Frame f{a, normalized(b), normalized(cross(a, normalized(b)))};
      exact.push_back(f);
      const double sc = alignment(nm, f);
      if (sc > best_score + kClearlyBetter) {
        best = f;
        best_score = sc;
      }
    }
  exact.push_back(identity);
  double refined_score = 0;
  Frame refined = best;
  for (const Frame& f : exact) {
    double sc = 0;
    const Frame g = refine(nm, f, sc);
    if (sc > refined_score) {
      refined = g;
      refined_score = sc;
    }
  }
  if (refined_score > best_score + kClearlyBetter) best = refined;
  return best;
}

double lattice_offset(const Surface& s, const Vec3& e, double spacing, double gap) {
  // Faces within 10 degrees of facing +-e, by their coordinate along e.
  std::vector<std::pair<double, double>> faces;  // (coordinate, signed area: + faces +e)
  const Normals tn = triangle_normals(s);
  for (std::size_t i = 0; i < tn.n.size(); ++i) {
    const double d = dot(tn.n[i], e);
    if (std::abs(d) < std::cos(10 * std::numbers::pi / 180)) continue;
    faces.emplace_back(dot(tn.centroid[i], e), d > 0 ? tn.area[i] : -tn.area[i]);
  }
  if (faces.empty()) return 0.5 * spacing;
  // The distance from each face inward to the first plane that keeps its points, per offset.
  double best = 0, best_cost = 0;
  constexpr int kSteps = 64;
  for (int i = 0; i < kSteps; ++i) {
    const double phi = spacing * i / kSteps;
    double cost = 0;
    for (const auto& [c, w] : faces) {
      // Material lies below a face facing +e, above one facing -e.
      const double inward = w > 0 ? c - phi : phi - c;
      double g = inward - spacing * std::floor(inward / spacing);
      if (g < gap) g += spacing;
      cost += std::abs(w) * g;
    }
    if (i == 0 || cost < best_cost - 1e-12 * std::abs(best_cost)) {
      best = phi;
      best_cost = cost;
    }
  }
  return best;
}

Lattice surface_lattice(const Surface& s, double spacing, double gap, bool aligned) {
  Lattice l;
  l.spacing = spacing;
  if (aligned) l.axes = lattice_frame(s);
  Vec3 origin;
  for (int k = 0; k < 3; ++k) {
    const auto ks = static_cast<std::size_t>(k);
    const Vec3& e = l.axes[ks];
    double cmin = dot(s.vertices[0], e), cmax = cmin;
    for (const auto& p : s.vertices) {
      cmin = std::min(cmin, dot(p, e));
      cmax = std::max(cmax, dot(p, e));
    }
    double phi;
    if (aligned) {
      phi = lattice_offset(s, e, spacing, gap);
    } else {
      const double ext = cmax - cmin;
      phi = cmin + 0.5 * (ext - std::floor(ext / spacing) * spacing);
    }
    const auto lo = static_cast<std::int64_t>(std::floor((cmin - phi) / spacing));
    l.count[ks] = static_cast<std::int64_t>(std::ceil((cmax - phi) / spacing)) - lo + 1;
    origin[k] = phi + static_cast<double>(lo) * spacing;
    l.offset[k] = (phi - spacing * std::floor(phi / spacing)) / spacing;
  }
  l.base = l.axes[0] * origin[0] + l.axes[1] * origin[1] + l.axes[2] * origin[2];
  return l;
}

}  // namespace hc
