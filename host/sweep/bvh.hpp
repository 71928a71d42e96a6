// Bounding volume hierarchy over a part's triangles, in the part's own frame, built once
// per part (Embree's rtcBuildBVH builder, flattened into our compact layout) and traversed
// by our own queries under any rigid transform - never rebuilt per pose.
//
// Layout: nodes[0] is the root. An inner node's children are nodes[first] and
// nodes[first + 1]; a leaf holds prims[first .. first + count).
#pragma once

#include <cstdint>
#include <vector>

#include "core/mesh.hpp"
#include "sweep/hd/hd_geometry.hpp"  // BvhNode

namespace cadmate {

struct Bvh {
    std::vector<BvhNode> nodes;
    std::vector<uint32_t> prims;  // triangle indices
};

// Builds over the triangles of `mesh` (degenerate triangles are kept: their boxes are flat).
Bvh build_bvh(const Mesh& mesh, uint32_t max_leaf_size = 4);

}  // namespace cadmate
