// VTK unstructured grids: XML .vtu (written with ASCII DataArrays; read ASCII, base64 binary and
// raw appended, optionally zlib-compressed) and legacy .vtk (ASCII, 4.2 layout written, 4.2 and 5.1
// read). Region ids travel as the cell data array "region".
#include <algorithm>
#include <cmath>
#include <cstring>
#include <optional>

#include <zlib.h>

#include <fmt/format.h>

#include "io/formats.h"
#include "io/node_order.h"
#include "io/out_buffer.h"
#include "io/text_reader.h"
#include "util/error.h"

namespace hc::io {

namespace {

int vtk_type(ElemType t) {
  switch (t) {
    case ElemType::Tet4: return 10;
    case ElemType::Hex8: return 12;
    case ElemType::Prism6: return 13;
    case ElemType::Pyramid5: return 14;
    case ElemType::Tet10: return 24;
    case ElemType::Hex20: return 25;
    case ElemType::Prism15: return 26;
  }
  return 0;
}

bool from_vtk_type(std::int64_t v, ElemType& t) {
  switch (v) {
    case 10: t = ElemType::Tet4; return true;
    case 12: t = ElemType::Hex8; return true;
    case 13: t = ElemType::Prism6; return true;
    case 14: t = ElemType::Pyramid5; return true;
    case 24: t = ElemType::Tet10; return true;
    case 25: t = ElemType::Hex20; return true;
    case 26: t = ElemType::Prism15; return true;
    default: return false;
  }
}

// Builds the mesh from flat VTK arrays (connectivity in VTK order), checking everything.
Mesh assemble(std::vector<Vec3> points, const std::vector<std::int64_t>& conn, const std::vector<std::int64_t>& offsets,
              const std::vector<std::int64_t>& types, const std::vector<std::int64_t>* region, const TextReader& r) {
  if (offsets.size() != types.size())
    r.fail(fmt::format("{} cell offsets but {} cell types", offsets.size(), types.size()));
  if (region && region->size() != types.size())
    r.fail(fmt::format("cell data 'region' has {} values for {} cells", region->size(), types.size()));
  const auto np = static_cast<std::int64_t>(points.size());
  ElementCollector col;
  std::int64_t begin = 0;
  std::int32_t f[20], ours[20];
  for (std::size_t c = 0; c < types.size(); ++c) {
    ElemType t{};
    if (!from_vtk_type(types[c], t))
      r.fail(fmt::format("cell {} has VTK cell type {}, which is not supported", c, types[c]),
             "hexconform reads VTK types 10, 12, 13, 14, 24, 25, 26 (tet, hex, wedge, pyramid, quadratic tet/hex/wedge)");
    const std::int64_t end = offsets[c];
    const int npe = nodes_per_element(t);
    if (end - begin != npe || end > static_cast<std::int64_t>(conn.size()))
      r.fail(fmt::format("cell {} ({}) has {} points, expected {}", c, to_string(t), end - begin, npe));
    for (int k = 0; k < npe; ++k) {
      const auto v = conn[static_cast<std::size_t>(begin + k)];
      if (v < 0 || v >= np) r.fail(fmt::format("cell {} names point {}, but there are {} points", c, v, np));
      f[k] = static_cast<std::int32_t>(v);
    }
    from_file_order(vtk_order(t), std::span<const std::int32_t>(f, static_cast<std::size_t>(npe)), ours);
    std::int32_t reg = -1;
    if (region) reg = static_cast<std::int32_t>(std::clamp<std::int64_t>((*region)[c], 0, 0x7fffffff));
    col.add(t, ours, static_cast<std::int64_t>(c), reg);
    begin = end;
  }
  if (begin != static_cast<std::int64_t>(conn.size()))
    r.fail(fmt::format("the connectivity has {} entries but the cells use {}", conn.size(), begin));
  Mesh m;
  m.nodes = std::move(points);
  col.finish(m);
  return m;
}

// ---- XML ----

struct XmlTag {
  std::string_view name;
  std::string_view attrs;
  std::size_t begin = 0, end = 0;  // offsets of '<' and one past '>'
  bool self_closing = false;
  std::optional<std::string_view> attr(std::string_view key) const {
    std::size_t p = 0;
    while ((p = attrs.find(key, p)) != std::string_view::npos) {
      const bool word_start = p == 0 || attrs[p - 1] == ' ' || attrs[p - 1] == '\t' || attrs[p - 1] == '\n' || attrs[p - 1] == '\r';
      std::size_t q = p + key.size();
      while (q < attrs.size() && attrs[q] == ' ') ++q;
      if (word_start && q < attrs.size() && attrs[q] == '=') {
        ++q;
        while (q < attrs.size() && attrs[q] == ' ') ++q;
        if (q < attrs.size() && (attrs[q] == '"' || attrs[q] == '\'')) {
          const char quote = attrs[q];
          const auto e = attrs.find(quote, q + 1);
          if (e == std::string_view::npos) return std::nullopt;
          return attrs.substr(q + 1, e - q - 1);
        }
      }
      p += key.size();
    }
    return std::nullopt;
  }
};

class XmlScanner {
 public:
  XmlScanner(std::string_view d, const std::string& name) : d_(d), name_(name) {}
  std::int64_t line_at(std::size_t off) const {
    return 1 + std::count(d_.begin(), d_.begin() + static_cast<std::ptrdiff_t>(std::min(off, d_.size())), '\n');
  }
  [[noreturn]] void fail(std::size_t off, const std::string& what, const std::string& hint = {}) const {
    throw Error(ErrorKind::BadInput, what, Location{name_, line_at(off), -1}, hint);
  }
  // Next element tag (not a closing tag, comment, or declaration) named name, from pos; nullopt if none
  // before the limit.
  std::optional<XmlTag> find(std::string_view tag, std::size_t from, std::size_t limit) const {
    std::size_t p = from;
    while (true) {
      p = d_.find('<', p);
      if (p == std::string_view::npos || p >= limit) return std::nullopt;
      if (d_.compare(p + 1, tag.size(), tag) == 0 && p + 1 + tag.size() < d_.size()) {
        const char c = d_[p + 1 + tag.size()];
        if (c == ' ' || c == '>' || c == '/' || c == '\n' || c == '\t' || c == '\r') {
          const auto e = d_.find('>', p);
          if (e == std::string_view::npos) fail(p, fmt::format("unterminated <{}> tag", tag), "the file is truncated");
          XmlTag t;
          t.name = tag;
          t.begin = p;
          t.end = e + 1;
          t.self_closing = d_[e - 1] == '/';
          t.attrs = d_.substr(p + 1 + tag.size(), e - (p + 1 + tag.size()) - (t.self_closing ? 1 : 0));
          return t;
        }
      }
      ++p;
    }
  }
  // Offset of the closing tag </tag> after from.
  std::size_t close(std::string_view tag, std::size_t from, std::size_t open_at) const {
    const auto p = d_.find(fmt::format("</{}", tag), from);
    if (p == std::string_view::npos) fail(open_at, fmt::format("<{}> is never closed", tag), "the file is truncated");
    return p;
  }
  std::string_view data() const { return d_; }
  const std::string& name() const { return name_; }

 private:
  std::string_view d_;
  const std::string& name_;
};

struct DataArray {
  XmlTag tag;
  std::size_t content_begin = 0, content_end = 0;
};

std::vector<DataArray> data_arrays(const XmlScanner& x, std::size_t from, std::size_t limit) {
  std::vector<DataArray> out;
  std::size_t p = from;
  while (auto t = x.find("DataArray", p, limit)) {
    DataArray a{*t, t->end, t->end};
    if (!t->self_closing) {
      a.content_end = x.close("DataArray", t->end, t->begin);
      p = a.content_end;
    } else {
      p = t->end;
    }
    const auto fmt_attr = t->attr("format");
    if (fmt_attr && *fmt_attr != "ascii" && *fmt_attr != "binary" && *fmt_attr != "appended")
      x.fail(t->begin, fmt::format("DataArray format '{}' is not supported", show(*fmt_attr)));
    out.push_back(a);
  }
  return out;
}

template <class T, class F>
std::vector<T> parse_values(const XmlScanner& x, const DataArray& a, std::size_t expected, F&& parse) {
  TextReader r(x.data().substr(a.content_begin, a.content_end - a.content_begin), x.name(), x.line_at(a.content_begin));
  std::vector<T> v;
  v.reserve(std::min(expected, (a.content_end - a.content_begin) / 2 + 1));
  while (!r.at_end()) v.push_back(parse(r));
  return v;
}

// How binary DataArrays are stored: header integer size, zlib compression, the appended block.
struct Encoding {
  std::size_t header_bytes = 4;  // header_type UInt32 (VTK's default) or UInt64
  bool zlib = false;
  std::string_view appended;     // the bytes after '_' in <AppendedData>, if any
  bool appended_base64 = false;
  std::size_t appended_at = 0;   // file offset of appended, for messages
};

int b64(char c) {
  if (c >= 'A' && c <= 'Z') return c - 'A';
  if (c >= 'a' && c <= 'z') return c - 'a' + 26;
  if (c >= '0' && c <= '9') return c - '0' + 52;
  if (c == '+') return 62;
  if (c == '/') return 63;
  return -1;
}

// Decodes base64 text (whitespace ignored) from chars[pos..) until `bytes` bytes are out or a
// padded group ends; pos is left after the last group used. False on a bad character or too few.
bool b64_decode(std::string_view chars, std::size_t& pos, std::size_t bytes, std::string& out) {
  out.clear();
  int group[4];
  int n = 0;
  while (out.size() < bytes && pos < chars.size()) {
    const char c = chars[pos++];
    if (c == ' ' || c == '\n' || c == '\r' || c == '\t') continue;
    if (c == '=') {
      group[n++] = 0;
      if (n < 4) continue;
      // Padded group: 1 or 2 bytes.
      const std::size_t keep = chars[pos - 2] == '=' ? 1 : 2;
      const unsigned v = (unsigned(group[0]) << 18) | (unsigned(group[1]) << 12) | (unsigned(group[2]) << 6) | unsigned(group[3]);
      out.push_back(static_cast<char>(v >> 16));
      if (keep == 2) out.push_back(static_cast<char>((v >> 8) & 0xff));
      n = 0;
      break;
    }
    const int d = b64(c);
    if (d < 0) return false;
    group[n++] = d;
    if (n == 4) {
      const unsigned v = (unsigned(group[0]) << 18) | (unsigned(group[1]) << 12) | (unsigned(group[2]) << 6) | unsigned(group[3]);
      out.push_back(static_cast<char>(v >> 16));
      out.push_back(static_cast<char>((v >> 8) & 0xff));
      out.push_back(static_cast<char>(v & 0xff));
      n = 0;
    }
  }
  if (out.size() < bytes) return false;
  out.resize(bytes);
  return true;
}

std::uint64_t read_uint(const char* p, std::size_t bytes) {
  if (bytes == 8) {
    std::uint64_t v;
    std::memcpy(&v, p, 8);
    return v;
  }
  std::uint32_t v;
  std::memcpy(&v, p, 4);
  return v;
}

std::size_t scalar_bytes(std::string_view type) {
  if (type == "Int8" || type == "UInt8") return 1;
  if (type == "Int16" || type == "UInt16") return 2;
  if (type == "Int32" || type == "UInt32" || type == "Float32") return 4;
  if (type == "Int64" || type == "UInt64" || type == "Float64") return 8;
  return 0;
}

double scalar_at(const char* p, std::string_view type) {
  auto get = [p](auto v) {
    std::memcpy(&v, p, sizeof v);
    return static_cast<double>(v);
  };
  if (type == "Int8") return get(std::int8_t{});
  if (type == "UInt8") return get(std::uint8_t{});
  if (type == "Int16") return get(std::int16_t{});
  if (type == "UInt16") return get(std::uint16_t{});
  if (type == "Int32") return get(std::int32_t{});
  if (type == "UInt32") return get(std::uint32_t{});
  if (type == "Int64") return get(std::int64_t{});
  if (type == "UInt64") return get(std::uint64_t{});
  if (type == "Float32") return get(float{});
  return get(double{});
}

// The raw bytes of a binary (base64 inline) or appended DataArray, inflated when compressed.
std::string binary_bytes(const XmlScanner& x, const DataArray& a, const Encoding& enc) {
  const bool appended = a.tag.attr("format") == std::optional<std::string_view>("appended");
  const std::size_t hs = enc.header_bytes;
  auto bad = [&](const std::string& what) -> std::string {
    x.fail(a.tag.begin, fmt::format("binary DataArray: {}", what), "the file is truncated or garbled");
  };
  // A byte source: raw appended bytes, or base64 text (inline or appended) decoded on demand.
  std::string_view chars;
  bool raw = false;
  if (appended) {
    std::int64_t off = -1;
    if (auto o = a.tag.attr("offset")) parse_int(*o, off);
    if (off < 0 || static_cast<std::size_t>(off) > enc.appended.size()) bad("missing or bad offset");
    chars = enc.appended.substr(static_cast<std::size_t>(off));
    raw = !enc.appended_base64;
  } else {
    chars = x.data().substr(a.content_begin, a.content_end - a.content_begin);
  }
  std::size_t pos = 0;
  std::string tmp;
  // Next n bytes of the stream; base64 header and data are encoded as separate chunks.
  auto take = [&](std::size_t n, bool) -> std::string {
    if (raw) {
      if (chars.size() - pos < n) bad("data runs past the end of the file");
      std::string r(chars.substr(pos, n));
      pos += n;
      return r;
    }
    if (!b64_decode(chars, pos, n, tmp)) bad("bad or short base64 data");
    return tmp;
  };
  if (!enc.zlib) {
    const std::uint64_t n = read_uint(take(hs, true).data(), hs);
    if (n > x.data().size() * 2 + 64) bad(fmt::format("claims {} bytes", n));
    if (!raw) {
      // VTK encodes the size and the data as two base64 chunks (the first one padded); meshio
      // encodes them as one.
      std::size_t s0 = 0;
      while (s0 < chars.size() && (chars[s0] == ' ' || chars[s0] == '\n' || chars[s0] == '\r' || chars[s0] == '\t')) ++s0;
      const std::size_t hchars = 4 * ((hs + 2) / 3);
      if (s0 + hchars > chars.size() || chars[s0 + hchars - 1] != '=') {
        pos = s0;
        return take(static_cast<std::size_t>(hs + n), true).substr(hs);
      }
    }
    return take(static_cast<std::size_t>(n), true);
  }
  const std::string h0 = take(3 * hs, true);
  const std::uint64_t nb = read_uint(h0.data(), hs), bs = read_uint(h0.data() + hs, hs),
                      last = read_uint(h0.data() + 2 * hs, hs);
  if (nb > x.data().size() || bs > (1ull << 31) || last > bs) bad("bad compression header");
  // With base64, the header (3 + nb sizes) is one chunk: decode it again whole.
  std::vector<std::uint64_t> csize(static_cast<std::size_t>(nb));
  if (!raw) {
    pos = 0;
    const std::string h = take(static_cast<std::size_t>((3 + nb) * hs), true);
    for (std::size_t i = 0; i < nb; ++i) csize[i] = read_uint(h.data() + (3 + i) * hs, hs);
  } else {
    const std::string h = take(static_cast<std::size_t>(nb * hs), true);
    for (std::size_t i = 0; i < nb; ++i) csize[i] = read_uint(h.data() + i * hs, hs);
  }
  std::uint64_t total_c = 0;
  for (auto c : csize) {
    if (c > x.data().size()) bad("compressed block larger than the file");
    total_c += c;
  }
  const std::string comp = take(static_cast<std::size_t>(total_c), true);
  std::string out;
  std::size_t cpos = 0;
  for (std::size_t i = 0; i < nb; ++i) {
    const std::uint64_t want = (i + 1 == nb && last) ? last : bs;
    // Deflate inflates at most about 1032:1: a larger claim is a lie, not worth the memory.
    if (want > 1100 * csize[i] + 1024) bad(fmt::format("a zlib block of {} bytes claims {} bytes", csize[i], want));
    const std::size_t at = out.size();
    out.resize(at + static_cast<std::size_t>(want));
    uLongf got = static_cast<uLongf>(want);
    if (uncompress(reinterpret_cast<Bytef*>(out.data() + at), &got, reinterpret_cast<const Bytef*>(comp.data() + cpos),
                   static_cast<uLong>(csize[i])) != Z_OK || got != want)
      bad("a zlib block does not inflate");
    cpos += static_cast<std::size_t>(csize[i]);
  }
  return out;
}

// Values of any DataArray as doubles (ASCII parsed, binary decoded).
std::vector<double> values(const XmlScanner& x, const DataArray& a, const Encoding& enc, std::size_t expected) {
  const auto f = a.tag.attr("format");
  if (!f || *f == "ascii")
    return parse_values<double>(x, a, expected, [](TextReader& r) { return r.real("value"); });
  const auto type = a.tag.attr("type").value_or("");
  const std::size_t sb = scalar_bytes(type);
  if (!sb) x.fail(a.tag.begin, fmt::format("DataArray type '{}' is not supported", show(type)));
  const std::string bytes = binary_bytes(x, a, enc);
  if (bytes.size() % sb) x.fail(a.tag.begin, "binary DataArray size is not a whole number of values");
  std::vector<double> v(bytes.size() / sb);
  for (std::size_t i = 0; i < v.size(); ++i) {
    v[i] = scalar_at(bytes.data() + i * sb, type);
    if (!std::isfinite(v[i])) x.fail(a.tag.begin, "non-finite value in a DataArray", "NaN or infinite coordinates");
  }
  return v;
}

std::vector<std::int64_t> ints(const XmlScanner& x, const DataArray& a, const Encoding& enc, std::size_t expected) {
  const auto f = a.tag.attr("format");
  if (!f || *f == "ascii")
    return parse_values<std::int64_t>(x, a, expected, [](TextReader& r) { return r.integer("integer value"); });
  const auto v = values(x, a, enc, expected);
  std::vector<std::int64_t> out(v.size());
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (v[i] != std::floor(v[i]) || std::fabs(v[i]) > 9e15) x.fail(a.tag.begin, "an integer array holds a non-integer");
    out[i] = static_cast<std::int64_t>(v[i]);
  }
  return out;
}

}  // namespace

Mesh read_vtu(std::string_view data, const std::string& name) {
  XmlScanner x(data, name);
  const auto file = x.find("VTKFile", 0, data.size());
  if (!file) x.fail(0, "no <VTKFile> element", "not a VTK XML file");
  if (file->attr("type") != std::optional<std::string_view>("UnstructuredGrid"))
    x.fail(file->begin, "the VTK file is not an UnstructuredGrid");
  Encoding enc;
  if (auto c = file->attr("compressor"); c && !c->empty()) {
    if (*c != "vtkZLibDataCompressor")
      x.fail(file->begin, fmt::format("compressor {} is not supported", show(*c)), "use zlib, or no compression");
    enc.zlib = true;
  }
  if (auto bo = file->attr("byte_order"); bo && *bo != "LittleEndian")
    x.fail(file->begin, "big-endian .vtu is not supported");
  if (auto ht = file->attr("header_type"); ht && *ht == "UInt64") enc.header_bytes = 8;
  // Raw appended data may contain any byte: tags are only searched before it.
  std::size_t xml_end = data.size();
  if (auto ad = x.find("AppendedData", 0, data.size())) {
    xml_end = ad->begin;
    enc.appended_base64 = ad->attr("encoding") == std::optional<std::string_view>("base64");
    const auto us = data.find('_', ad->end);
    if (us == std::string_view::npos) x.fail(ad->begin, "<AppendedData> has no '_' marker");
    enc.appended = data.substr(us + 1);
    enc.appended_at = us + 1;
  }
  const auto piece = x.find("Piece", file->end, xml_end);
  if (!piece) x.fail(file->end, "no <Piece> element");
  std::int64_t np = -1, nc = -1;
  if (auto a = piece->attr("NumberOfPoints")) parse_int(*a, np);
  if (auto a = piece->attr("NumberOfCells")) parse_int(*a, nc);
  if (np < 0 || nc < 0) x.fail(piece->begin, "<Piece> lacks a valid NumberOfPoints / NumberOfCells");
  const std::size_t piece_end = x.close("Piece", piece->end, piece->begin);
  if (x.find("Piece", piece->end, piece_end) || x.find("Piece", piece_end + 1, xml_end))
    x.fail(piece_end, "several <Piece> elements are not supported");

  std::vector<Vec3> points;
  {
    const auto pts = x.find("Points", piece->end, piece_end);
    if (!pts) x.fail(piece->begin, "no <Points> in the piece");
    const auto arrays = data_arrays(x, pts->end, x.close("Points", pts->end, pts->begin));
    if (arrays.empty()) x.fail(pts->begin, "<Points> has no DataArray");
    const auto& a = arrays.front();
    if (auto nc3 = a.tag.attr("NumberOfComponents"); !nc3 || *nc3 != "3")
      x.fail(a.tag.begin, "points must have NumberOfComponents=\"3\"");
    const auto v = values(x, a, enc, 3 * static_cast<std::size_t>(np));
    if (v.size() % 3) x.fail(a.tag.begin, "the points array does not hold whole x y z triples");
    points.resize(v.size() / 3);
    for (std::size_t i = 0; i < points.size(); ++i) points[i] = {v[3 * i], v[3 * i + 1], v[3 * i + 2]};
    if (static_cast<std::int64_t>(points.size()) != np)
      x.fail(a.tag.begin, fmt::format("NumberOfPoints is {} but the points array holds {}", np, points.size()));
  }
  const auto cells = x.find("Cells", piece->end, piece_end);
  if (!cells) x.fail(piece->begin, "no <Cells> in the piece");
  std::vector<std::int64_t> conn, offsets, types, region;
  bool have[3] = {false, false, false};
  for (const auto& a : data_arrays(x, cells->end, x.close("Cells", cells->end, cells->begin))) {
    const auto nm = a.tag.attr("Name");
    if (!nm) continue;
    if (*nm == "connectivity") conn = ints(x, a, enc, 8 * static_cast<std::size_t>(nc)), have[0] = true;
    else if (*nm == "offsets") offsets = ints(x, a, enc, static_cast<std::size_t>(nc)), have[1] = true;
    else if (*nm == "types") types = ints(x, a, enc, static_cast<std::size_t>(nc)), have[2] = true;
  }
  if (!have[0] || !have[1] || !have[2]) x.fail(cells->begin, "<Cells> needs connectivity, offsets and types arrays");
  if (static_cast<std::int64_t>(types.size()) != nc)
    x.fail(cells->begin, fmt::format("NumberOfCells is {} but there are {} cell types", nc, types.size()));
  bool have_region = false;
  if (const auto cd = x.find("CellData", piece->end, piece_end); cd && !cd->self_closing) {
    for (const auto& a : data_arrays(x, cd->end, x.close("CellData", cd->end, cd->begin)))
      if (a.tag.attr("Name") == std::optional<std::string_view>("region")) {
        region = ints(x, a, enc, static_cast<std::size_t>(nc));
        have_region = true;
      }
  }
  TextReader ctx(data, name, x.line_at(cells->begin));
  return assemble(std::move(points), conn, offsets, types, have_region ? &region : nullptr, ctx);
}

void write_vtu(std::ostream& os, const Mesh& m) {
  OutBuffer out(os);
  const std::size_t ne = m.num_elements();
  out.print("<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n");
  out.print("<UnstructuredGrid>\n<Piece NumberOfPoints=\"{}\" NumberOfCells=\"{}\">\n", m.nodes.size(), ne);
  out.print("<Points>\n<DataArray type=\"Float64\" Name=\"Points\" NumberOfComponents=\"3\" format=\"ascii\">\n");
  for (const auto& p : m.nodes) out.print("{} {} {}\n", p.x, p.y, p.z);
  out.print("</DataArray>\n</Points>\n<Cells>\n<DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n");
  std::int32_t f[20];
  for (const auto& b : m.blocks) {
    const auto perm = vtk_order(b.type);
    const int npe = nodes_per_element(b.type);
    for (std::size_t i = 0; i < b.size(); ++i) {
      to_file_order(perm, b.element(i), f);
      out.print("{}", f[0]);
      for (int k = 1; k < npe; ++k) out.print(" {}", f[k]);
      out.put('\n');
    }
  }
  out.print("</DataArray>\n<DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n");
  std::int64_t off = 0;
  for (const auto& b : m.blocks)
    for (std::size_t i = 0; i < b.size(); ++i) out.print("{}\n", off += nodes_per_element(b.type));
  out.print("</DataArray>\n<DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">\n");
  for (const auto& b : m.blocks)
    for (std::size_t i = 0; i < b.size(); ++i) out.print("{}\n", vtk_type(b.type));
  out.print("</DataArray>\n</Cells>\n");
  if (m.has_regions()) {
    out.print("<CellData Scalars=\"region\">\n<DataArray type=\"Int32\" Name=\"region\" format=\"ascii\">\n");
    for (const auto& b : m.blocks)
      for (std::size_t i = 0; i < b.size(); ++i) out.print("{}\n", b.region.empty() ? 0 : b.region[i]);
    out.print("</DataArray>\n</CellData>\n");
  }
  out.print("</Piece>\n</UnstructuredGrid>\n</VTKFile>\n");
}

// ---- legacy ----

Mesh read_vtk_legacy(std::string_view data, const std::string& name) {
  TextReader r(data, name);
  const auto head = r.rest_of_line();
  if (head.rfind("# vtk DataFile Version", 0) != 0) r.fail("the first line is not '# vtk DataFile Version x.y'", "not a legacy VTK file");
  r.rest_of_line();  // title
  const auto enc = lower(r.token("ASCII or BINARY"));
  if (enc == "binary") r.fail("binary legacy VTK is not supported", "write it as ASCII or as .vtu");
  if (enc != "ascii") r.fail(fmt::format("expected ASCII or BINARY, found '{}'", show(enc)));
  if (lower(r.token("DATASET")) != "dataset" || lower(r.token("dataset type")) != "unstructured_grid")
    r.fail("expected 'DATASET UNSTRUCTURED_GRID'", "only unstructured grids hold volume meshes");
  std::vector<Vec3> points;
  std::vector<std::int64_t> conn, offsets, types, region;
  bool have_points = false, have_cells = false, have_types = false, have_region = false;
  std::size_t ncells = 0;
  while (!r.at_end()) {
    const auto kw = lower(r.token("keyword"));
    if (kw == "points") {
      const std::size_t n = r.count("number of points", 6);
      r.token("point data type");
      points.resize(n);
      for (auto& p : points) {
        p.x = r.real("x coordinate");
        p.y = r.real("y coordinate");
        p.z = r.real("z coordinate");
      }
      have_points = true;
    } else if (kw == "cells") {
      const std::size_t a = r.count("number of cells", 2);
      const std::size_t b = r.count("cell list size", 2);
      if (lower(r.peek()) == "offsets") {  // 5.1 layout: a = cells + 1 offsets, b = connectivity size
        r.token("OFFSETS");
        r.token("offset type");
        std::vector<std::int64_t> o(a);
        for (auto& v : o) v = r.integer("offset");
        if (lower(r.token("CONNECTIVITY")) != "connectivity") r.fail("expected CONNECTIVITY after OFFSETS");
        r.token("connectivity type");
        conn.resize(b);
        for (auto& v : conn) v = r.integer("point index");
        if (o.empty() || o.front() != 0) r.fail("OFFSETS must start with 0");
        offsets.assign(o.begin() + 1, o.end());
        ncells = a - 1;
      } else {
        ncells = a;
        conn.reserve(b);
        offsets.reserve(a);
        for (std::size_t c = 0; c < a; ++c) {
          const auto k = r.integer("point count of a cell");
          if (k < 0 || k > 64) r.fail(fmt::format("cell {} claims {} points", c, k));
          for (std::int64_t i = 0; i < k; ++i) conn.push_back(r.integer("point index"));
          offsets.push_back(static_cast<std::int64_t>(conn.size()));
        }
        if (conn.size() + a != b) r.fail(fmt::format("CELLS announces a list size of {} but holds {}", b, conn.size() + a));
      }
      have_cells = true;
    } else if (kw == "cell_types") {
      const std::size_t n = r.count("number of cell types", 2);
      types.resize(n);
      for (auto& v : types) v = r.integer("cell type");
      have_types = true;
    } else if (kw == "cell_data") {
      const std::size_t n = r.count("number of cell values", 2);
      // SCALARS / FIELD arrays until POINT_DATA or the end; only "region" is kept.
      while (!r.at_end()) {
        const auto k2 = lower(r.peek());
        if (k2 == "scalars") {
          r.token("SCALARS");
          const std::string nm(r.token("array name"));
          r.token("data type");
          std::int64_t comps = 1;
          if (lower(r.peek()) != "lookup_table") comps = r.integer("number of components");
          if (lower(r.token("LOOKUP_TABLE")) != "lookup_table") r.fail("expected LOOKUP_TABLE");
          r.token("table name");
          if (comps < 1 || comps > 9) r.fail("implausible component count");
          std::vector<std::int64_t> vals;
          for (std::size_t i = 0; i < n * static_cast<std::size_t>(comps); ++i) {
            const double v = std::clamp(r.real("cell value"), -1e15, 1e15);
            if (comps == 1) vals.push_back(static_cast<std::int64_t>(v));
          }
          if (nm == "region" && comps == 1) region = std::move(vals), have_region = true;
        } else if (k2 == "field") {
          r.token("FIELD");
          r.token("field name");
          const std::size_t na = r.count("number of arrays", 2);
          for (std::size_t a = 0; a < na; ++a) {
            const std::string nm(r.token("array name"));
            const std::size_t comps = r.count("components", 1);
            const std::size_t tuples = r.count("tuples", 1);
            r.token("data type");
            std::vector<std::int64_t> vals;
            for (std::size_t i = 0; i < comps * tuples; ++i)
              vals.push_back(static_cast<std::int64_t>(std::clamp(r.real("field value"), -1e15, 1e15)));
            if (nm == "region" && comps == 1) region = std::move(vals), have_region = true;
          }
        } else {
          break;
        }
      }
    } else if (kw == "point_data" || kw == "metadata") {
      break;  // nothing more we need
    } else {
      r.fail(fmt::format("unexpected keyword '{}'", show(kw)));
    }
  }
  if (!have_points) r.fail("no POINTS section");
  if (!have_cells || !have_types) r.fail("no CELLS / CELL_TYPES sections");
  if (types.size() != ncells) r.fail(fmt::format("CELLS has {} cells but CELL_TYPES {}", ncells, types.size()));
  return assemble(std::move(points), conn, offsets, types, have_region ? &region : nullptr, r);
}

void write_vtk_legacy(std::ostream& os, const Mesh& m) {
  OutBuffer out(os);
  const std::size_t ne = m.num_elements();
  out.print("# vtk DataFile Version 4.2\nhexconform mesh\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS {} double\n", m.nodes.size());
  for (const auto& p : m.nodes) out.print("{} {} {}\n", p.x, p.y, p.z);
  std::size_t size = 0;
  for (const auto& b : m.blocks) size += b.size() * static_cast<std::size_t>(nodes_per_element(b.type) + 1);
  out.print("CELLS {} {}\n", ne, size);
  std::int32_t f[20];
  for (const auto& b : m.blocks) {
    const auto perm = vtk_order(b.type);
    const int npe = nodes_per_element(b.type);
    for (std::size_t i = 0; i < b.size(); ++i) {
      to_file_order(perm, b.element(i), f);
      out.print("{}", npe);
      for (int k = 0; k < npe; ++k) out.print(" {}", f[k]);
      out.put('\n');
    }
  }
  out.print("CELL_TYPES {}\n", ne);
  for (const auto& b : m.blocks)
    for (std::size_t i = 0; i < b.size(); ++i) out.print("{}\n", vtk_type(b.type));
  if (m.has_regions()) {
    out.print("CELL_DATA {}\nSCALARS region int 1\nLOOKUP_TABLE default\n", ne);
    for (const auto& b : m.blocks)
      for (std::size_t i = 0; i < b.size(); ++i) out.print("{}\n", b.region.empty() ? 0 : b.region[i]);
  }
}

}  // namespace hc::io
