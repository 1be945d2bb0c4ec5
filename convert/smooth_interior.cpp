#include "convert/smooth_interior.h"

#include <algorithm>
#include <vector>

#include "mesh/geometry.h"
#include "mesh/topology.h"

namespace hc::conv {

SmoothStats smooth_interior(Mesh& m, const SmoothOptions& opt) {
  SmoothStats st;
  struct El {
    ElemType type;
    const std::int32_t* n;
    int nc;
  };
  std::vector<El> els;
  els.reserve(m.num_elements());
  for (const auto& b : m.blocks) {
    const int npe = nodes_per_element(b.type), nc = corners_per_element(b.type);
    for (std::size_t i = 0; i < b.size(); ++i) els.push_back({b.type, b.conn.data() + i * static_cast<std::size_t>(npe), nc});
  }
  auto sj = [&](const El& e) {
    return min_scaled_jacobian(e.type, std::span<const std::int32_t>(e.n, static_cast<std::size_t>(e.nc)), m.nodes);
  };
  std::vector<double> q(els.size());
  double qmin = 1;
  for (std::size_t i = 0; i < els.size(); ++i) qmin = std::min(qmin, q[i] = sj(els[i]));
  st.min_sj_before = st.min_sj_after = qmin;
  if (els.empty()) return st;

  std::vector<char> fixed(m.nodes.size(), 0);
  for (const auto& f : boundary_faces(m))
    for (int k = 0; k < f.size; ++k) fixed[static_cast<std::size_t>(f.nodes[k])] = 1;

  // Node -> elements (CSR).
  std::vector<std::uint32_t> start(m.nodes.size() + 1, 0);
  for (const auto& e : els)
    for (int k = 0; k < e.nc; ++k) ++start[static_cast<std::size_t>(e.n[k]) + 1];
  for (std::size_t i = 0; i < m.nodes.size(); ++i) start[i + 1] += start[i];
  std::vector<std::uint32_t> adj(start.back());
  {
    std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
    for (std::size_t i = 0; i < els.size(); ++i)
      for (int k = 0; k < els[i].nc; ++k) adj[fill[static_cast<std::size_t>(els[i].n[k])]++] = static_cast<std::uint32_t>(i);
  }
  std::vector<std::int32_t> cand;
  for (std::size_t v = 0; v < m.nodes.size(); ++v) {
    if (fixed[v] || start[v] == start[v + 1]) continue;
    for (auto i = start[v]; i < start[v + 1]; ++i)
      if (q[adj[i]] < opt.target) {
        cand.push_back(static_cast<std::int32_t>(v));
        break;
      }
  }
  st.candidates = cand.size();
  std::vector<double> trial;
  for (int s = 0; s < opt.sweeps; ++s) {
    std::size_t moved = 0;
    for (auto v : cand) {
      const auto b = start[static_cast<std::size_t>(v)], e = start[static_cast<std::size_t>(v) + 1];
      double q0 = 2;
      Vec3 target{};
      for (auto i = b; i < e; ++i) {
        q0 = std::min(q0, q[adj[i]]);
        Vec3 c{};
        const El& el = els[adj[i]];
        for (int k = 0; k < el.nc; ++k) c += m.nodes[static_cast<std::size_t>(el.n[k])];
        target += c / el.nc;
      }
      target /= static_cast<double>(e - b);
      const Vec3 old = m.nodes[static_cast<std::size_t>(v)];
      bool accepted = false;
      for (double t : {1.0, 0.5, 0.25}) {
        m.nodes[static_cast<std::size_t>(v)] = old + (target - old) * t;
        trial.clear();
        double q1 = 2;
        for (auto i = b; i < e; ++i) {
          trial.push_back(sj(els[adj[i]]));
          q1 = std::min(q1, trial.back());
        }
        if (q1 > q0 + 1e-9) {
          for (auto i = b; i < e; ++i) q[adj[i]] = trial[i - b];
          accepted = true;
          break;
        }
      }
      if (!accepted) m.nodes[static_cast<std::size_t>(v)] = old;
      else ++moved;
    }
    st.moves += moved;
    if (moved == 0) break;
  }
  st.min_sj_after = *std::min_element(q.begin(), q.end());
  return st;
}

}  // namespace hc::conv
