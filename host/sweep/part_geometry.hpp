// Everything the collision test needs about one part, precomputed once in the part's own
// frame and shared read-only by every thread: double-precision vertices, the BVH,
// winding-number moments per BVH node, and a few deep interior points (for the shared
// depth D of SPEC 5).
#pragma once

#include <memory>
#include <vector>

#include "core/mesh.hpp"
#include "core/pose.hpp"
#include "sweep/bvh.hpp"
#include "sweep/hd/hd_geometry.hpp"

namespace cadmate {

// Per-node moments for the hierarchical generalised winding number (dipole far field).
struct WindingMoment {
    Vec3 centroid;       // area-weighted centroid of the node's triangles
    Vec3 normal_area;    // sum of area-weighted normals (0.5 * (b - a) x (c - a))
    double radius = 0;   // max distance from centroid to the node's vertices
};

struct DeepPoint {
    Vec3 p;              // part-local point inside the part
    double depth = 0;    // its distance to the part's surface
};

struct PartGeometry {
    std::vector<Vec3> v;
    std::vector<std::array<uint32_t, 3>> tri;
    std::vector<Vec3> normal;            // unit outward normal per triangle (zero if degenerate)
    std::vector<Vec3> vertex_normal;     // angle-weighted pseudo-normal per vertex
    std::vector<Vec3> edge_normal;       // per triangle edge (3 t + k: edge k -> k+1): sum of both faces' normals
    std::vector<char> vertex_reliable;   // no sliver triangle around the vertex: its pseudo-normal is trustworthy
    std::vector<char> edge_reliable;     // per triangle edge, as edge_normal
    // Every edge walked as often one way as the other (watertight, or non-manifold edges whose
    // faces pair up: four along an edge, two each way): the surface is a closed 2-cycle, so
    // the winding number is an integer, constant on each connected piece of space off it.
    // What the pair test's disjointness certificates and the chunk certificate need.
    bool integer_winding = false;
    // Watertight (every edge shared by exactly two triangles in opposite directions) and passed
    // shortcut_checks.hpp: inside-ness by pseudo-normals.
    bool closed = false;
    Bvh bvh;
    std::vector<WindingMoment> moments;  // parallel to bvh.nodes
    std::vector<hd::NodeSlab> slabs;     // parallel to bvh.nodes (touched-triangle pruning)
    std::vector<DeepPoint> deep;         // deepest first
    std::vector<hd::BoundaryEdge> boundary;  // the unbalanced edges (none when integer_winding)
    double boundary_weight = 0;              // the sum of their weights (a quick gradient bound)
    std::vector<hd::BoundaryCluster> boundary_clusters;  // runs of nearby edges, for the far field
    Vec3 cap_apex = Vec3::Zero();            // apex of the cone closing them (hd::exact_winding)
    Aabb box;                            // local bounding box
    double radius = 0;                   // max |v| (the local origin is the bbox centre)
};

std::shared_ptr<const PartGeometry> build_part_geometry(const Mesh& mesh);

// The flat-array view the pair test reads (host and device share that code). Points into g,
// which must outlive it.
hd::GeomView view(const PartGeometry& g);

// Eigen's 3-vectors as the plain structs of the shared code (same layout: three doubles).
inline hd::V3 to_hd(const Vec3& x) { return hd::V3{x.x(), x.y(), x.z()}; }
inline Vec3 from_hd(const hd::V3& x) { return Vec3(x.x, x.y, x.z); }
hd::Rigid to_hd(const RigidTransform& T);

}  // namespace cadmate
