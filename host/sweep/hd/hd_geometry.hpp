// A part's collision geometry as flat arrays: what the pair test reads, on the CPU (views of
// PartGeometry's vectors) and on the GPU (the same arrays uploaded once per part). Plain
// pointers and counts, no ownership.
#pragma once

#include "sweep/hd/hd_vec.hpp"

namespace cadmate {

// One BVH node (32 bytes). nodes[0] is the root; an inner node's children are nodes[first]
// and nodes[first + 1]; a leaf holds prims[first .. first + count).
struct BvhNode {
    float lo[3], hi[3];
    uint32_t first = 0;  // inner: index of the left child (right = first + 1); leaf: first prim
    uint32_t count = 0;  // 0 = inner node, else number of prims in the leaf
    CADMATE_HD bool leaf() const { return count != 0; }
};

}  // namespace cadmate

namespace cadmate::hd {

struct Tri3 {
    uint32_t i[3];
};

// Per-node moments for the hierarchical generalised winding number (dipole far field).
struct Moment {
    V3 centroid;     // area-weighted centroid of the node's triangles
    V3 normal_area;  // sum of area-weighted normals
    double radius;   // max distance from centroid to the node's vertices
};

// Per-node slab: every vertex under the node projects onto the unit `axis` (the direction of
// the node's area-weighted normal sum) within [lo, hi]. For a few adjacent faces of a curved
// or slanted wall the slab is far thinner than the node's box, so it proves a nearby query
// triangle disjoint from the whole node where the box cannot. Zero axis: no slab kept.
struct NodeSlab {
    V3 axis;
    double lo, hi;
};

// An edge of a surface whose winding number is not an integer, walked `mult` more times a -> b
// than b -> a (its multiplicity in the surface's boundary chain): weight = mult * length / (4 pi).
// Off the surface the winding number's gradient is the Biot-Savart field of these edges alone.
struct BoundaryEdge {
    V3 a, b;
    double weight;
    double mult;
};

// A run of consecutive boundary edges (near each other: sorted along a space-filling curve)
// and what the gradient bound needs of them from afar: the ball (centre, radius) holding them,
// |sum of mult (b - a)| / (4 pi) (their net current: near 0 for a crack's two rims, walked
// opposite ways) and the sum of their weights.
struct BoundaryCluster {
    V3 centre;
    double radius;
    double net;
    double weight;
    uint32_t first, count;
};

struct Deep {
    V3 p;          // part-local point inside the part
    double depth;  // its distance to the part's surface
};

struct GeomView {
    const V3* v = nullptr;
    const Tri3* tri = nullptr;
    const V3* normal = nullptr;         // per triangle, unit outward (zero if degenerate)
    const V3* vertex_normal = nullptr;  // angle-weighted pseudo-normal per vertex
    const V3* edge_normal = nullptr;    // per triangle edge (3 t + k)
    const uint8_t* vertex_reliable = nullptr;
    const uint8_t* edge_reliable = nullptr;
    const BvhNode* nodes = nullptr;
    const uint32_t* prims = nullptr;
    const Moment* moments = nullptr;    // parallel to nodes
    const NodeSlab* slabs = nullptr;    // parallel to nodes (nullptr: none)
    const Deep* deep = nullptr;
    const BoundaryEdge* boundary = nullptr;  // empty when integer_winding
    const BoundaryCluster* clusters = nullptr;  // runs of `boundary` (nullptr: none)
    uint32_t num_tri = 0, num_nodes = 0, num_deep = 0, num_boundary = 0, num_clusters = 0;
    double boundary_weight = 0;  // sum of the boundary edges' weights
    V3 cap_apex{0, 0, 0};        // apex of the cone that closes the boundary chain (hd::exact_winding)
    V3 box_lo{0, 0, 0}, box_hi{0, 0, 0};  // local bounding box
    bool integer_winding = false;
    bool closed = false;
};

// Vertex k of triangle t.
CADMATE_HD V3 vert(const GeomView& g, uint32_t t, int k) { return g.v[g.tri[t].i[k]]; }

}  // namespace cadmate::hd
