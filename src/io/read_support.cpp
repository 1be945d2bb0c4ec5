#include <algorithm>
#include <numeric>

#include <fmt/format.h>

#include "io/formats.h"
#include "util/error.h"

namespace hc::io {

bool IdMap::add(std::int64_t id, std::int32_t index) {
  if (id >= 0 && id < dense_limit_) {
    const auto i = static_cast<std::size_t>(id);
    if (i >= dense_.size()) dense_.resize(std::max(i + 1, dense_.size() * 2), -1);
    if (dense_[i] >= 0) return false;
    dense_[i] = index;
    return true;
  }
  return sparse_.emplace(id, index).second;
}

std::int32_t IdMap::find(std::int64_t id) const {
  if (id >= 0 && id < dense_limit_) {
    const auto i = static_cast<std::size_t>(id);
    return i < dense_.size() ? dense_[i] : -1;
  }
  const auto it = sparse_.find(id);
  return it == sparse_.end() ? -1 : it->second;
}

void ElementCollector::add(ElemType t, const std::int32_t* nodes, std::int64_t id, std::int32_t region) {
  int& s = slot_[static_cast<int>(t)];
  if (s < 0) {
    s = static_cast<int>(blocks_.size());
    blocks_.push_back(Pending{t, {}, {}, {}, false});
  }
  auto& b = blocks_[static_cast<std::size_t>(s)];
  b.conn.insert(b.conn.end(), nodes, nodes + nodes_per_element(t));
  b.region.push_back(region);
  b.any_region |= region >= 0;
  b.id.push_back(id);
  ++count_;
}

void ElementCollector::finish(Mesh& m) {
  bool any_region = false;
  for (const auto& b : blocks_) any_region |= b.any_region;
  for (auto& b : blocks_) {
    ElementBlock out{b.type, {}, {}};
    const std::size_t n = b.id.size();
    const auto npe = static_cast<std::size_t>(nodes_per_element(b.type));
    if (std::is_sorted(b.id.begin(), b.id.end())) {
      out.conn = std::move(b.conn);
      if (any_region) out.region = std::move(b.region);
    } else {
      std::vector<std::uint32_t> order(n);
      std::iota(order.begin(), order.end(), 0u);
      std::stable_sort(order.begin(), order.end(), [&](auto a, auto c) { return b.id[a] < b.id[c]; });
      out.conn.resize(b.conn.size());
      for (std::size_t i = 0; i < n; ++i)
        std::copy_n(b.conn.begin() + static_cast<std::ptrdiff_t>(order[i] * npe), npe,
                    out.conn.begin() + static_cast<std::ptrdiff_t>(i * npe));
      if (any_region) {
        out.region.resize(n);
        for (std::size_t i = 0; i < n; ++i) out.region[i] = b.region[order[i]];
      }
    }
    for (auto& r : out.region) r = std::max(r, 0);
    m.blocks.push_back(std::move(out));
  }
  blocks_.clear();
}

void check_node_refs(const Mesh& m, const std::string& name, ErrorKind kind) {
  const auto n = static_cast<std::int64_t>(m.nodes.size());
  for (std::size_t i = 0; i < m.nodes.size(); ++i)
    if (!is_finite(m.nodes[i]))
      throw Error(kind, fmt::format("node {} has a non-finite coordinate", i), Location{name},
                  "NaN or infinite coordinates");
  std::size_t gid = 0;
  for (const auto& b : m.blocks) {
    const std::size_t npe = static_cast<std::size_t>(nodes_per_element(b.type));
    for (std::size_t i = 0; i < b.conn.size(); ++i) {
      if (b.conn[i] < 0 || b.conn[i] >= n)
        throw Error(kind,
                    fmt::format("{} element names node index {} but the file has {} nodes", to_string(b.type),
                                b.conn[i], n),
                    Location{name, -1, static_cast<std::int64_t>(gid + i / npe)});
    }
    gid += b.size();
  }
}

}  // namespace hc::io
