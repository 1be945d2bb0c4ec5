// STL: ASCII (multi-solid) or binary, auto-detected; coincident vertices merged with a hash grid;
// the surface's topology checked (open / non-manifold / inconsistent edges, non-manifold vertices,
// components, enclosed volume).
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <numeric>
#include <unordered_map>

#include <fmt/format.h>

#include "io/mesh_io.h"
#include "io/out_buffer.h"
#include "io/text_reader.h"
#include "mesh/geometry.h"
#include "util/atomic_file.h"
#include "util/error.h"

namespace hc {

namespace {

static_assert(std::endian::native == std::endian::little, "binary STL code assumes a little-endian host");

constexpr std::size_t kMaxExamples = 3;  // per kind of defect

struct RawSoup {
  std::vector<Vec3> corners;  // 3 per triangle
  std::vector<std::int32_t> solid;
  std::vector<std::string> names;
  bool binary = false;
};

bool starts_with_solid(std::string_view d) {
  std::size_t i = 0;
  while (i < d.size() && (d[i] == ' ' || d[i] == '\t' || d[i] == '\r' || d[i] == '\n')) ++i;
  return d.size() - i >= 5 && io::lower(d.substr(i, 5)) == "solid";
}

// A file that starts with "solid" and whose size also fits the binary layout: ASCII only when
// the bytes after the header look like text with facets in them.
bool looks_like_ascii(std::string_view d) {
  const std::size_t n = std::min<std::size_t>(d.size(), 4096);
  for (std::size_t i = 0; i < n; ++i) {
    const auto c = static_cast<unsigned char>(d[i]);
    if (c != '\n' && c != '\r' && c != '\t' && (c < 32 || c > 126)) return false;
  }
  return io::lower(d.substr(0, n)).find("facet") != std::string::npos;
}

void read_binary(std::string_view d, const std::string& name, RawSoup& s) {
  if (d.size() < 84)
    throw_bad_input(name, -1, fmt::format("binary STL is {} bytes, shorter than its 84-byte header", d.size()),
                    "the file is truncated or not an STL");
  std::uint32_t n = 0;
  std::memcpy(&n, d.data() + 80, 4);
  const std::uint64_t expected = 84 + 50ull * n;
  if (d.size() < expected)
    throw_bad_input(name, -1,
                    fmt::format("binary STL header announces {} triangles ({} bytes) but the file has {} bytes", n,
                                expected, d.size()),
                    "the file is truncated");
  s.corners.resize(3ull * n);
  for (std::uint32_t t = 0; t < n; ++t) {
    const char* p = d.data() + 84 + 50ull * t + 12;
    for (int k = 0; k < 3; ++k) {
      float xyz[3];
      std::memcpy(xyz, p + 12 * k, 12);
      const Vec3 v{xyz[0], xyz[1], xyz[2]};
      if (!is_finite(v))
        throw Error(ErrorKind::BadInput, fmt::format("triangle {} has a non-finite coordinate", t),
                    Location{name, -1, t}, "NaN or infinite coordinates");
      s.corners[3ull * t + k] = v;
    }
  }
  s.binary = true;
}

void read_ascii(std::string_view d, const std::string& name, RawSoup& s) {
  io::TextReader r(d, name);
  auto expect = [&](std::string_view word) {
    const auto t = r.token(std::string(word).c_str());
    if (io::lower(t) != word) r.fail(fmt::format("expected '{}', found '{}'", word, io::show(t)));
  };
  int solids = 0;
  while (!r.at_end()) {
    const auto t = r.token("solid");
    if (io::lower(t) != "solid") r.fail(fmt::format("expected 'solid', found '{}'", io::show(t)));
    auto nm = r.rest_of_line();
    while (!nm.empty() && (nm.front() == ' ' || nm.front() == '\t')) nm.remove_prefix(1);
    while (!nm.empty() && (nm.back() == ' ' || nm.back() == '\t')) nm.remove_suffix(1);
    s.names.emplace_back(nm);
    for (;;) {
      const auto w = io::lower(r.token("'facet' or 'endsolid'"));
      if (w == "endsolid") {
        r.skip_line();
        break;
      }
      if (w != "facet") r.fail(fmt::format("expected 'facet' or 'endsolid', found '{}'", io::show(w)));
      expect("normal");
      for (int k = 0; k < 3; ++k) {
        double v;
        const auto nt = r.token("normal component");
        if (!io::parse_real(nt, v)) r.fail(fmt::format("expected a normal component, found '{}'", io::show(nt)));
      }
      expect("outer");
      expect("loop");
      for (int k = 0; k < 3; ++k) {
        expect("vertex");
        Vec3 v;
        v.x = r.real("x coordinate");
        v.y = r.real("y coordinate");
        v.z = r.real("z coordinate");
        s.corners.push_back(v);
      }
      expect("endloop");
      expect("endfacet");
      s.solid.push_back(solids);
    }
    ++solids;
  }
  if (solids == 0) r.fail("no 'solid' in the file");
  if (solids == 1) {
    s.solid.clear();
    s.names.clear();
  }
}

// Hash grid over cells of size cell; each occupied cell keeps a chain of vertex ids.
struct CellKey {
  std::int64_t i, j, k;
  friend bool operator==(const CellKey&, const CellKey&) = default;
};
struct CellHash {
  std::size_t operator()(const CellKey& c) const noexcept {
    std::uint64_t h = static_cast<std::uint64_t>(c.i) * 0x9E3779B97F4A7C15ull;
    h ^= static_cast<std::uint64_t>(c.j) * 0xC2B2AE3D27D4EB4Full + (h << 6) + (h >> 2);
    h ^= static_cast<std::uint64_t>(c.k) * 0x165667B19E3779F9ull + (h << 6) + (h >> 2);
    return static_cast<std::size_t>(h);
  }
};

// Merges points closer than tol (first come is the representative); returns the id per input point.
std::vector<std::int32_t> merge_points(const std::vector<Vec3>& pts, double tol, const BoundingBox& box,
                                       std::vector<Vec3>& out) {
  const double diag = box.diagonal();
  const double cell = std::max({8 * tol, diag * 1e-12, 1e-300});
  std::unordered_map<CellKey, std::int32_t, CellHash> head;
  head.reserve(pts.size() / 2 + 16);
  std::vector<std::int32_t> next;
  std::vector<std::int32_t> ids(pts.size());
  const double tol2 = tol * tol;
  auto cell_of = [&](double v, double lo) { return static_cast<std::int64_t>(std::floor((v - lo) / cell)); };
  for (std::size_t p = 0; p < pts.size(); ++p) {
    const Vec3& v = pts[p];
    const CellKey c{cell_of(v.x, box.min.x), cell_of(v.y, box.min.y), cell_of(v.z, box.min.z)};
    // Neighbour cells matter only on the sides where v is within tol of the cell boundary.
    int lo[3], hi[3];
    const double f[3] = {v.x - box.min.x - c.i * cell, v.y - box.min.y - c.j * cell, v.z - box.min.z - c.k * cell};
    for (int a = 0; a < 3; ++a) {
      lo[a] = f[a] <= tol ? -1 : 0;
      hi[a] = f[a] >= cell - tol ? 1 : 0;
    }
    std::int32_t found = -1;
    for (int di = lo[0]; di <= hi[0] && found < 0; ++di)
      for (int dj = lo[1]; dj <= hi[1] && found < 0; ++dj)
        for (int dk = lo[2]; dk <= hi[2] && found < 0; ++dk) {
          const auto it = head.find(CellKey{c.i + di, c.j + dj, c.k + dk});
          if (it == head.end()) continue;
          for (std::int32_t q = it->second; q >= 0; q = next[static_cast<std::size_t>(q)])
            if (norm2(out[static_cast<std::size_t>(q)] - v) <= tol2) {
              found = q;
              break;
            }
        }
    if (found < 0) {
      found = static_cast<std::int32_t>(out.size());
      out.push_back(v);
      auto [it, fresh] = head.try_emplace(c, -1);
      next.push_back(it->second);
      it->second = found;
    }
    ids[p] = found;
  }
  return ids;
}

std::string vtx(const Surface& s, std::int32_t v) {
  const auto& p = s.vertices[static_cast<std::size_t>(v)];
  return fmt::format("{} ({:.6g}, {:.6g}, {:.6g})", v, p.x, p.y, p.z);
}

struct Dsu {
  std::vector<std::int32_t> p;
  explicit Dsu(std::size_t n) : p(n) { std::iota(p.begin(), p.end(), 0); }
  std::int32_t find(std::int32_t x) {
    while (p[static_cast<std::size_t>(x)] != x) x = p[static_cast<std::size_t>(x)] = p[static_cast<std::size_t>(p[static_cast<std::size_t>(x)])];
    return x;
  }
  bool unite(std::int32_t a, std::int32_t b) {
    a = find(a);
    b = find(b);
    if (a == b) return false;
    p[static_cast<std::size_t>(a)] = b;
    return true;
  }
};

}  // namespace

SurfaceReport analyse_surface(const Surface& s) {
  SurfaceReport rep;
  const std::size_t nt = s.triangles.size();
  const std::size_t nv = s.vertices.size();
  rep.input_triangles = nt;
  rep.merged_vertices = nv;
  std::size_t ex_dup = 0, ex_open = 0, ex_nm = 0, ex_inc = 0, ex_nmv = 0, ex_deg = 0;

  for (std::size_t t = 0; t < nt; ++t) {
    const auto& tri = s.triangles[t];
    for (auto v : tri)
      if (v < 0 || static_cast<std::size_t>(v) >= nv)
        throw Error(ErrorKind::Internal, "analyse_surface: triangle names a missing vertex", Location{{}, -1, static_cast<std::int64_t>(t)});
    if (tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2]) {
      ++rep.degenerate_triangles;
      if (ex_deg++ < kMaxExamples) rep.examples.push_back(fmt::format("degenerate triangle {} (repeated vertex {})", t, tri[0] == tri[1] || tri[0] == tri[2] ? tri[0] : tri[1]));
    }
  }

  // Duplicates: same vertex set as an earlier triangle.
  {
    std::vector<std::pair<std::array<std::int32_t, 3>, std::uint32_t>> keys(nt);
    for (std::size_t t = 0; t < nt; ++t) {
      auto k = s.triangles[t];
      std::sort(k.begin(), k.end());
      keys[t] = {k, static_cast<std::uint32_t>(t)};
    }
    std::sort(keys.begin(), keys.end());
    for (std::size_t i = 1; i < nt; ++i)
      if (keys[i].first == keys[i - 1].first) {
        ++rep.duplicate_triangles;
        if (ex_dup++ < kMaxExamples)
          rep.examples.push_back(fmt::format("duplicate triangle {} has the vertices of triangle {}", keys[i].second, keys[i - 1].second));
      }
  }

  // Edges: directed half-edges sorted by undirected key.
  struct Half {
    std::int32_t a, b;  // a < b
    std::uint32_t tri;
    bool forward;       // true when the triangle runs a -> b
  };
  std::vector<Half> he;
  he.reserve(3 * nt);
  for (std::size_t t = 0; t < nt; ++t) {
    const auto& tri = s.triangles[t];
    for (int k = 0; k < 3; ++k) {
      const auto u = tri[k], w = tri[(k + 1) % 3];
      if (u == w) continue;
      he.push_back({std::min(u, w), std::max(u, w), static_cast<std::uint32_t>(t), u < w});
    }
  }
  std::sort(he.begin(), he.end(), [](const Half& x, const Half& y) {
    return x.a != y.a ? x.a < y.a : (x.b != y.b ? x.b < y.b : x.tri < y.tri);
  });
  Dsu comp(nt);
  for (std::size_t i = 0; i < he.size();) {
    std::size_t j = i;
    while (j < he.size() && he[j].a == he[i].a && he[j].b == he[i].b) ++j;
    const std::size_t uses = j - i;
    for (std::size_t k = i + 1; k < j; ++k) comp.unite(static_cast<std::int32_t>(he[i].tri), static_cast<std::int32_t>(he[k].tri));
    if (uses == 1) {
      ++rep.open_edges;
      if (ex_open++ < kMaxExamples)
        rep.examples.push_back(fmt::format("open edge between vertices {} and {}", vtx(s, he[i].a), vtx(s, he[i].b)));
    } else if (uses > 2) {
      ++rep.nonmanifold_edges;
      if (ex_nm++ < kMaxExamples)
        rep.examples.push_back(fmt::format("non-manifold edge between vertices {} and {} used by {} triangles", vtx(s, he[i].a), vtx(s, he[i].b), uses));
    } else if (he[i].forward == he[i + 1].forward) {
      ++rep.inconsistent_edges;
      if (ex_inc++ < kMaxExamples)
        rep.examples.push_back(fmt::format("triangles {} and {} run the same way along the edge between vertices {} and {} (inconsistent orientation)", he[i].tri, he[i + 1].tri, vtx(s, he[i].a), vtx(s, he[i].b)));
    }
    i = j;
  }
  {
    std::vector<char> seen(nt, 0);
    for (std::size_t t = 0; t < nt; ++t) {
      const auto r = static_cast<std::size_t>(comp.find(static_cast<std::int32_t>(t)));
      if (!seen[r]) {
        seen[r] = 1;
        ++rep.components;
      }
    }
  }

  // Non-manifold vertices: the triangles around a vertex, joined across the edges at that
  // vertex, must form a single fan.
  {
    std::vector<std::uint32_t> start(nv + 1, 0);
    for (const auto& tri : s.triangles)
      for (auto v : tri) ++start[static_cast<std::size_t>(v) + 1];
    for (std::size_t v = 0; v < nv; ++v) start[v + 1] += start[v];
    std::vector<std::uint32_t> inc(start.back());
    std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
    for (std::size_t t = 0; t < nt; ++t)
      for (auto v : s.triangles[t]) inc[fill[static_cast<std::size_t>(v)]++] = static_cast<std::uint32_t>(t);
    std::vector<std::pair<std::int32_t, std::int32_t>> spokes;  // (other vertex, local triangle)
    for (std::size_t v = 0; v < nv; ++v) {
      const std::size_t b = start[v], e = start[v + 1];
      if (e - b < 2) continue;
      spokes.clear();
      for (std::size_t i = b; i < e; ++i) {
        const auto& tri = s.triangles[inc[i]];
        for (auto w : tri)
          if (w != static_cast<std::int32_t>(v)) spokes.push_back({w, static_cast<std::int32_t>(i - b)});
      }
      std::sort(spokes.begin(), spokes.end());
      Dsu fan(e - b);
      std::size_t fans = e - b;
      for (std::size_t i = 1; i < spokes.size(); ++i)
        if (spokes[i].first == spokes[i - 1].first && fan.unite(spokes[i].second, spokes[i - 1].second)) --fans;
      if (fans > 1) {
        ++rep.nonmanifold_vertices;
        if (ex_nmv++ < kMaxExamples)
          rep.examples.push_back(fmt::format("non-manifold vertex {}: {} separate fans of triangles meet there", vtx(s, static_cast<std::int32_t>(v)), fans));
      }
    }
  }

  // Enclosed volume, about the box centre for accuracy.
  const auto box = bounding_box(s.vertices);
  const Vec3 c = box.empty ? Vec3{} : (box.min + box.max) * 0.5;
  double vol = 0;
  for (const auto& tri : s.triangles) {
    const Vec3 a = s.vertices[static_cast<std::size_t>(tri[0])] - c;
    const Vec3 b = s.vertices[static_cast<std::size_t>(tri[1])] - c;
    const Vec3 d = s.vertices[static_cast<std::size_t>(tri[2])] - c;
    vol += triple(a, b, d);
  }
  rep.enclosed_volume = vol / 6.0;
  return rep;
}

Surface read_stl_from_memory(std::string_view d, const std::string& name, SurfaceReport* report,
                             const StlReadOptions& opt) {
  if (d.empty()) throw_bad_input(name, -1, "empty file");
  RawSoup soup;
  bool binary;
  std::uint64_t binary_size = 0;
  if (d.size() >= 84) {
    std::uint32_t n = 0;
    std::memcpy(&n, d.data() + 80, 4);
    binary_size = 84 + 50ull * n;
  }
  // Size first (84 + 50 n), then content: binary files may start with "solid" too, and some
  // exporters pad binary files at the end.
  if (binary_size == d.size() && binary_size > 0)
    binary = !(starts_with_solid(d) && looks_like_ascii(d));
  else
    binary = !starts_with_solid(d) || (binary_size > 0 && d.size() > binary_size && !looks_like_ascii(d));
  if (binary) read_binary(d, name, soup);
  else read_ascii(d, name, soup);
  if (soup.corners.empty()) throw_bad_input(name, -1, "the STL has no triangles");

  const auto box = bounding_box(soup.corners);
  const double tol = std::max(0.0, opt.relative_merge_tolerance) * box.diagonal();
  Surface s;
  const auto ids = merge_points(soup.corners, tol, box, s.vertices);
  const std::size_t nt = soup.corners.size() / 3;
  s.triangles.reserve(nt);
  std::size_t repeated = 0, zero_area = 0;
  std::vector<std::string> deg_examples;
  const bool multi = !soup.solid.empty();
  for (std::size_t t = 0; t < nt; ++t) {
    const std::array<std::int32_t, 3> tri{ids[3 * t], ids[3 * t + 1], ids[3 * t + 2]};
    bool drop = false;
    if (tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2]) {
      ++repeated;
      drop = true;
      if (deg_examples.size() < kMaxExamples)
        deg_examples.push_back(fmt::format("input triangle {} collapses: two of its corners merge (removed)", t));
    } else {
      const Vec3& a = s.vertices[static_cast<std::size_t>(tri[0])];
      const Vec3& b = s.vertices[static_cast<std::size_t>(tri[1])];
      const Vec3& c = s.vertices[static_cast<std::size_t>(tri[2])];
      const double area2 = norm2(cross(b - a, c - a));
      const double lmax2 = std::max({norm2(b - a), norm2(c - b), norm2(a - c)});
      // Zero area: sine of the largest angle's complement below ~1e-14, i.e. collinear in doubles.
      // Kept: such a sliver closes the surface along its longest edge, and dropping it would turn
      // it into a hole; the mesher names it as degenerate.
      if (area2 <= 1e-28 * lmax2 * lmax2) {
        ++zero_area;
        if (deg_examples.size() < kMaxExamples)
          deg_examples.push_back(fmt::format("input triangle {} has zero area (collinear corners)", t));
      }
    }
    if (drop) continue;
    s.triangles.push_back(tri);
    if (multi) s.solid.push_back(soup.solid[t]);
  }
  if (multi) s.solid_names = soup.names;
  if (report) {
    *report = analyse_surface(s);
    report->binary = soup.binary;
    report->input_triangles = nt;
    report->merge_tolerance = tol;
    report->degenerate_triangles = repeated + zero_area;
    report->examples.insert(report->examples.begin(), deg_examples.begin(), deg_examples.end());
  }
  return s;
}

Surface read_stl(const std::filesystem::path& p, SurfaceReport* report, const StlReadOptions& opt) {
  const std::string data = io::load_file(p);
  return read_stl_from_memory(data, p.string(), report, opt);
}

void write_stl(const std::filesystem::path& p, const Surface& s, bool ascii) {
  for (const auto& tri : s.triangles)
    for (auto v : tri)
      if (v < 0 || static_cast<std::size_t>(v) >= s.vertices.size())
        throw Error(ErrorKind::Internal, "write_stl: a triangle names a missing vertex", Location{p.string()});
  auto normal = [&](const std::array<std::int32_t, 3>& t) {
    const Vec3& a = s.vertices[static_cast<std::size_t>(t[0])];
    return normalized(cross(s.vertices[static_cast<std::size_t>(t[1])] - a, s.vertices[static_cast<std::size_t>(t[2])] - a));
  };
  if (!ascii) {
    write_atomically(
        p,
        [&](std::ostream& os) {
          io::OutBuffer out(os);
          char header[80];
          std::memset(header, ' ', sizeof header);
          const char tag[] = "binary STL written by hexconform";
          std::memcpy(header, tag, sizeof tag - 1);
          out.write(header, 80);
          const auto n = static_cast<std::uint32_t>(s.triangles.size());
          out.write(reinterpret_cast<const char*>(&n), 4);
          for (const auto& t : s.triangles) {
            float rec[12];
            const Vec3 nn = normal(t);
            rec[0] = static_cast<float>(nn.x), rec[1] = static_cast<float>(nn.y), rec[2] = static_cast<float>(nn.z);
            for (int k = 0; k < 3; ++k) {
              const Vec3& v = s.vertices[static_cast<std::size_t>(t[k])];
              rec[3 + 3 * k] = static_cast<float>(v.x);
              rec[4 + 3 * k] = static_cast<float>(v.y);
              rec[5 + 3 * k] = static_cast<float>(v.z);
            }
            out.write(reinterpret_cast<const char*>(rec), 48);
            out.write("\0\0", 2);
          }
        },
        true);
    return;
  }
  write_atomically(p, [&](std::ostream& os) {
    io::OutBuffer out(os);
    const bool multi = !s.solid.empty() && s.solid.size() == s.triangles.size();
    std::int32_t nsolids = 1;
    if (multi) nsolids = std::max<std::int32_t>(1, *std::max_element(s.solid.begin(), s.solid.end()) + 1);
    for (std::int32_t sid = 0; sid < nsolids; ++sid) {
      const std::string nm = multi && static_cast<std::size_t>(sid) < s.solid_names.size()
                                 ? s.solid_names[static_cast<std::size_t>(sid)]
                                 : (multi ? fmt::format("solid{}", sid) : std::string("hexconform"));
      out.print("solid {}\n", nm);
      for (std::size_t t = 0; t < s.triangles.size(); ++t) {
        if (multi && s.solid[t] != sid) continue;
        const Vec3 nn = normal(s.triangles[t]);
        out.print("  facet normal {} {} {}\n    outer loop\n", nn.x, nn.y, nn.z);
        for (auto v : s.triangles[t]) {
          const Vec3& q = s.vertices[static_cast<std::size_t>(v)];
          out.print("      vertex {} {} {}\n", q.x, q.y, q.z);
        }
        out.print("    endloop\n  endfacet\n");
      }
      out.print("endsolid {}\n", nm);
    }
  });
}

}  // namespace hc
