// Whether a part may answer inside-ness by the pseudo-normal at the closest point (exact for
// a closed, consistently oriented surface that does not cross itself, is a 2-manifold at
// every vertex, and whose shells are each oriented outward from the solid; Baerentzen &
// Aanaes 2005) instead of the winding number. The build runs these on every watertight part;
// any failure turns the shortcut off (or, at a pinched vertex, off for that vertex alone).
#pragma once

#include <cstdint>
#include <vector>

#include "sweep/part_geometry.hpp"

namespace cadmate {

// A triangle too thin for its normal to mean anything (twice its area below 1e-4 of its
// longest edge squared).
bool is_sliver(const PartGeometry& g, size_t t);
// is_sliver of every triangle: computed once by the build, read by its checks below.
std::vector<char> sliver_triangles(const PartGeometry& g);

// The triangles around each vertex: those of vertex i are tris[start[i] .. start[i + 1]).
struct VertexFans {
    std::vector<uint32_t> start, tris;
};
VertexFans vertex_fans(const PartGeometry& g);

// The crossing test, in its two halves: some two triangles that share no vertex are not
// provably disjoint (separating axes, the sweep's margin), or some two that share exactly
// one vertex meet elsewhere. Read g's v and tri, and its BVH for the first half.
bool pairs_without_shared_vertex_cross(const PartGeometry& g);
bool fan_pairs_cross(const PartGeometry& g, const VertexFans& fans, const std::vector<char>& sliver);
bool surface_crosses_itself(const PartGeometry& g, const VertexFans& fans, const std::vector<char>& sliver);

// Per vertex, 1 where its triangles form more than one edge-connected fan (two sheets that
// touch at a point): the angle-weighted pseudo-normal there is not the theorem's.
std::vector<char> pinched_vertices(const PartGeometry& g, const VertexFans& fans);

// Per triangle, the edge-connected shell it belongs to (0, 1, ...); the count in *shells.
std::vector<uint32_t> shell_of_triangles(const PartGeometry& g, const VertexFans& fans, uint32_t* shells);

// On a surface that does not cross itself, the winding number next to shell S is S's own
// term plus the other shells' (a constant along S: they do not meet it), so the pseudo-normal
// agrees with it everywhere iff it agrees on both sides of one face of every shell: that is
// what an inside-out shell (winding number -1 inside) or one nested the same way round in
// another (2 inside, 1 between) fails. Probes each shell's largest non-sliver face just off
// its centre; false when one disagrees or a shell has no face to probe. Reads g as built, with
// g.closed set (the probes ask the shortcut).
bool shells_agree_with_winding_number(const PartGeometry& g, const VertexFans& fans, const std::vector<char>& sliver);

}  // namespace cadmate
