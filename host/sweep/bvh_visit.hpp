// Depth-first walk of a BVH shared by the unordered queries (triangles near a point,
// triangles touching a box, the hierarchical winding number). `enter(index, node)` says
// whether to open a node; `visit(triangle)` is called for every triangle of an opened leaf
// and returns false to stop the whole walk. Returns false when a visit stopped it.
#pragma once

#include <cstdint>

#include "sweep/bvh.hpp"

namespace cadmate {

template <class Enter, class Visit>
bool visit_bvh(const Bvh& bvh, Enter&& enter, Visit&& visit) {
    if (bvh.nodes.empty()) return true;
    uint32_t stack[128];  // Embree's builder is capped at depth 64
    int sp = 0;
    stack[sp++] = 0;
    while (sp > 0) {
        const uint32_t ni = stack[--sp];
        const BvhNode& n = bvh.nodes[ni];
        if (!enter(ni, n)) continue;
        if (n.leaf()) {
            for (uint32_t i = n.first; i < n.first + n.count; ++i)
                if (!visit(bvh.prims[i])) return false;
            continue;
        }
        if (sp + 2 > 128) continue;
        stack[sp++] = n.first;
        stack[sp++] = n.first + 1;
    }
    return true;
}

}  // namespace cadmate
