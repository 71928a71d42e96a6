// Edge topology for drawing: welds coincident vertices (files often repeat a vertex per
// face), classifies every edge as a feature edge (dihedral angle above a threshold, an open
// boundary, or shared by three or more faces) or a smooth edge (two faces meeting at a small
// angle: a candidate silhouette, decided per view), and gives crease-aware vertex normals.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <vector>

#include "core/mesh.hpp"

namespace cadmate {

struct WeldedMesh {
    std::vector<Eigen::Vector3f> v;                // unique positions
    std::vector<std::array<uint32_t, 3>> tri;      // parallel to the input triangles
    std::vector<Eigen::Vector3f> face_normal;      // unit, zero for degenerate triangles
};

// Merges vertices with bit-identical coordinates (-0 == +0); keeps triangle order.
WeldedMesh weld(const Mesh& m);

struct SmoothEdge {
    uint32_t a = 0, b = 0;    // welded vertex ids
    uint32_t f0 = 0, f1 = 0;  // the two faces
    bool flip1 = false;       // f1 walks the edge the same way as f0 (misoriented): negate its normal
};

struct EdgeSets {
    std::vector<std::array<uint32_t, 2>> feature;  // welded vertex ids
    std::vector<SmoothEdge> smooth;
};

// `angle_deg`: an edge whose faces' normals differ by more than this is a feature edge.
// Degenerate faces neither make nor suppress an edge (an edge next to one is dropped).
EdgeSets classify_edges(const WeldedMesh& w, double angle_deg);

// Per triangle corner (3 per triangle): the area-weighted average of the normals of the
// faces around that vertex within `angle_deg` of this face (so cylinders shade smoothly and
// box corners stay sharp). Falls back to the face normal.
std::vector<Eigen::Vector3f> crease_normals(const WeldedMesh& w, double angle_deg);

}  // namespace cadmate
