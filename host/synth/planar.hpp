// 2D building blocks for flat faces: regular polygons with exact axis vertices, and the
// triangulation of the ring between an outer loop and an inner (hole) loop.
//
// Validity argument used throughout synth (docs/synth.md): a face triangulation whose
// triangles are all counter-clockwise and whose edges pair up (interior edges twice,
// opposite ways; boundary edges once) covers every point of the face exactly once, by
// summing winding numbers. The pairing is checked on the finished solid by
// mesh_topology(); positivity is checked here, triangle by triangle, and a violation
// throws (a generator bug, never silent bad geometry).
#pragma once

#include <vector>

#include "synth/solid.hpp"

namespace cadmate::synth {

// Point k of a regular n-gon on the unit circle at angle phase + 2 pi k / n. Multiples
// of a quarter turn (with phase 0) are exact (0, +-1), so loops that must meet an axis
// (a hole's vertex facing a cell side) meet it exactly.
V2 unit_circle_point(int k, int n, double phase = 0.0);

// Radius of the polygon's vertices: a hole (or bore) polygon is CIRCUMSCRIBED about its
// nominal circle (vertices at r / cos(pi/n), edges tangent to the circle), a peg polygon
// INSCRIBED (vertices at r). A peg of radius r therefore never crosses a hole of radius r,
// whatever the two segment counts.
double polygon_vertex_radius(double r, int n, bool circumscribed);

// Area of that polygon: n/2 R^2 sin(2 pi / n) with R the vertex radius.
double polygon_area(double r, int n, bool circumscribed);

// 2D signed double area of (a, b, c).
double orient2d(const V2& a, const V2& b, const V2& c);

// Triangulate the ring between `outer` (counter-clockwise, around `centre`) and `inner`
// (counter-clockwise, inside `outer`), given as vertex ids into `pts`: a strip of m + n
// triangles walking both loops once, each triangle one outer edge or one inner edge.
// Among all such strips (dynamic programme over the monotone paths, starting from the
// inner vertex angularly nearest outer[0], then the next nearest) it returns the one
// whose worst triangle is best shaped, provided every triangle is counter-clockwise;
// with the edge pairing that makes it a valid triangulation (header comment). For a
// rectangle cell around a hole this is the corner/side fan. Throws std::logic_error when
// no such strip exists (a generator bug: parameters are chosen so one does).
std::vector<Tri> triangulate_ring(const std::vector<V2>& pts, const std::vector<uint32_t>& outer,
                                  const std::vector<uint32_t>& inner, const V2& centre);

// Throws std::logic_error unless every triangle is counter-clockwise with area > min_area.
void check_ccw(const std::vector<V2>& pts, const std::vector<Tri>& tris, const char* what,
               double min_area = 1e-14);

}  // namespace cadmate::synth
