// A part mesh prepared for drawing, built once per mesh and shared by every image: corner
// arrays (positions, crease-aware normals) in the part's own frame, its feature-edge
// segments, and the smooth edges from which each view picks its silhouettes.
#pragma once

#include <memory>
#include <vector>

#include "core/pose.hpp"
#include "render/feature_edges.hpp"

namespace cadmate {

constexpr double kDefaultFeatureAngleDeg = 30.0;

struct RenderMesh {
    std::vector<float> positions;      // 9 floats per triangle (3 corners), input triangle order
    std::vector<float> normals;        // 9 floats per triangle
    std::vector<float> feature_lines;  // 6 floats per feature edge (two endpoints)
    WeldedMesh welded;
    std::vector<SmoothEdge> smooth;
    double radius = 0;                 // max |v| (the local origin is the bounding-box centre)
    Aabb box;
    size_t triangles() const { return positions.size() / 9; }
};

std::shared_ptr<const RenderMesh> build_render_mesh(const Mesh& m, double feature_angle_deg = kDefaultFeatureAngleDeg);

// Appends (6 floats each) the smooth edges where one face is turned towards `eye_local`
// (the eye in the part's frame) and the other away: the outline of curved surfaces, which
// no fixed dihedral threshold finds.
void append_silhouettes(const RenderMesh& m, const Vec3& eye_local, std::vector<float>& out);

}  // namespace cadmate
