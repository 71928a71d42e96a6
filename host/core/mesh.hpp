// Triangle mesh in part-local coordinates (SPEC 2: origin at the bounding-box centre).
// Float vertices match what the dataset files store (PLY float32); all geometry that
// needs precision promotes to double at the point of use.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <vector>

namespace cadmate {

struct Mesh {
    std::vector<Eigen::Vector3f> vertices;
    std::vector<std::array<uint32_t, 3>> triangles;
};

struct Aabb {
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300);
    Eigen::Vector3d hi = Eigen::Vector3d::Constant(-1e300);
    void extend(const Eigen::Vector3d& p) {
        lo = lo.cwiseMin(p);
        hi = hi.cwiseMax(p);
    }
    void extend(const Aabb& b) {
        lo = lo.cwiseMin(b.lo);
        hi = hi.cwiseMax(b.hi);
    }
    bool empty() const { return (lo.array() > hi.array()).any(); }
    Eigen::Vector3d centre() const { return 0.5 * (lo + hi); }
    Eigen::Vector3d size() const { return hi - lo; }
};

// Edge-topology statistics of a triangle soup (by vertex index).
struct MeshTopology {
    size_t open_edges = 0;          // edges used by exactly one triangle
    size_t nonmanifold_edges = 0;   // edges used by three or more triangles
    size_t misoriented_edges = 0;   // shared edge walked the same way by both faces
    // Edges walked more often one way than the other: (a, b) with a < b and m = times walked
    // a -> b minus b -> a, sorted by (a, b). With none, the surface is a closed 2-cycle
    // (non-manifold edges allowed: four faces along an edge, two each way): its winding number
    // is an integer off the surface, constant on each piece of space it cuts. Otherwise they are
    // the surface's boundary chain.
    struct UnbalancedEdge {
        uint32_t a, b;
        int m;
    };
    std::vector<UnbalancedEdge> unbalanced;
    bool closed() const { return open_edges == 0 && nonmanifold_edges == 0; }
};

Aabb mesh_bounds(const Mesh& m);
MeshTopology mesh_topology(const Mesh& m);
// Signed volume by the divergence theorem (positive for outward-facing triangles).
double mesh_signed_volume(const Mesh& m);
double mesh_surface_area(const Mesh& m);

}  // namespace cadmate
