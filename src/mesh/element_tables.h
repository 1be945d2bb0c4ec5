// Local topology of every element type, written once: faces (outward, Abaqus S1..Sn order),
// edges (in the order of the quadratic mid-edge nodes), and the corner triples used for
// corner Jacobians. Quadratic types share the tables of their linear type: their first nodes
// are the corners, and mid-edge node k sits on edge k - corners.
//
// Orientation convention: an element is positive when every corner triple has a positive
// triple product. Faces are listed with their normal pointing out of a positive element
// (counter-clockwise seen from outside).
#pragma once

#include <array>
#include <cstdint>
#include <span>

#include "mesh/mesh.h"

namespace hc {

struct LocalFace {
  std::uint8_t size;                // 3 or 4 corner nodes
  std::array<std::uint8_t, 4> v;    // local corner ids, outward winding
};

struct CornerTriple {
  std::uint8_t corner;
  std::array<std::uint8_t, 3> nbr;  // edge vectors corner->nbr[0..2], right-handed when positive
};

struct ElementTable {
  std::span<const LocalFace> faces;
  std::span<const std::array<std::uint8_t, 2>> edges;
  // Corners where exactly three edges meet (all corners except a pyramid apex).
  std::span<const CornerTriple> corner_triples;
};

namespace tables {
// tet: faces S1 (0,1,2) S2 (0,3,1) S3 (1,3,2) S4 (2,3,0), wound outward.
inline constexpr LocalFace kTetFaces[] = {
    {3, {0, 2, 1, 0}}, {3, {0, 1, 3, 0}}, {3, {1, 2, 3, 0}}, {3, {2, 0, 3, 0}}};
inline constexpr std::array<std::uint8_t, 2> kTetEdges[] = {
    {0, 1}, {1, 2}, {2, 0}, {0, 3}, {1, 3}, {2, 3}};
inline constexpr CornerTriple kTetCorners[] = {
    {0, {1, 2, 3}}, {1, {2, 0, 3}}, {2, {0, 1, 3}}, {3, {0, 2, 1}}};

// pyramid: base 0-1-2-3, apex 4 on the side the base normal (p1-p0)x(p3-p0) points to.
inline constexpr LocalFace kPyramidFaces[] = {
    {4, {0, 3, 2, 1}}, {3, {0, 1, 4, 0}}, {3, {1, 2, 4, 0}}, {3, {2, 3, 4, 0}}, {3, {3, 0, 4, 0}}};
inline constexpr std::array<std::uint8_t, 2> kPyramidEdges[] = {
    {0, 1}, {1, 2}, {2, 3}, {3, 0}, {0, 4}, {1, 4}, {2, 4}, {3, 4}};
inline constexpr CornerTriple kPyramidCorners[] = {
    {0, {1, 3, 4}}, {1, {2, 0, 4}}, {2, {3, 1, 4}}, {3, {0, 2, 4}}};

// prism: triangle 0-1-2 with (p1-p0)x(p2-p0) pointing at triangle 3-4-5 (3,4,5 above 0,1,2).
inline constexpr LocalFace kPrismFaces[] = {
    {3, {0, 2, 1, 0}}, {3, {3, 4, 5, 0}}, {4, {0, 1, 4, 3}}, {4, {1, 2, 5, 4}}, {4, {2, 0, 3, 5}}};
inline constexpr std::array<std::uint8_t, 2> kPrismEdges[] = {
    {0, 1}, {1, 2}, {2, 0}, {3, 4}, {4, 5}, {5, 3}, {0, 3}, {1, 4}, {2, 5}};
inline constexpr CornerTriple kPrismCorners[] = {
    {0, {1, 2, 3}}, {1, {2, 0, 4}}, {2, {0, 1, 5}}, {3, {5, 4, 0}}, {4, {3, 5, 1}}, {5, {4, 3, 2}}};

// hex: 0-1-2-3 counter-clockwise seen from 4-5-6-7, which sit above 0..3.
inline constexpr LocalFace kHexFaces[] = {
    {4, {0, 3, 2, 1}}, {4, {4, 5, 6, 7}}, {4, {0, 1, 5, 4}},
    {4, {1, 2, 6, 5}}, {4, {2, 3, 7, 6}}, {4, {3, 0, 4, 7}}};
inline constexpr std::array<std::uint8_t, 2> kHexEdges[] = {
    {0, 1}, {1, 2}, {2, 3}, {3, 0}, {4, 5}, {5, 6}, {6, 7}, {7, 4}, {0, 4}, {1, 5}, {2, 6}, {3, 7}};
inline constexpr CornerTriple kHexCorners[] = {
    {0, {1, 3, 4}}, {1, {2, 0, 5}}, {2, {3, 1, 6}}, {3, {0, 2, 7}},
    {4, {7, 5, 0}}, {5, {4, 6, 1}}, {6, {5, 7, 2}}, {7, {6, 4, 3}}};
}  // namespace tables

// The table of this type (quadratic types return their linear type's table).
const ElementTable& element_table(ElemType t);

}  // namespace hc
