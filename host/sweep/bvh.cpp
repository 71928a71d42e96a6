#include "sweep/bvh.hpp"

#include <embree3/rtcore.h>

#include <algorithm>
#include <new>
#include <stdexcept>

#include "core/embree_device.hpp"

namespace cadmate {
namespace {

// Temporary nodes the Embree builder creates through our callbacks; flattened afterwards.
struct TempNode {
    bool leaf = false;
    // inner
    TempNode* child[2] = {nullptr, nullptr};
    RTCBounds bounds[2];
    // leaf
    uint32_t count = 0;
    uint32_t* prims = nullptr;
};

void* create_node(RTCThreadLocalAllocator alloc, unsigned int child_count, void*) {
    if (child_count != 2) return nullptr;  // maxBranchingFactor = 2
    void* mem = rtcThreadLocalAlloc(alloc, sizeof(TempNode), 16);
    return new (mem) TempNode();
}

void set_children(void* node, void** children, unsigned int count, void*) {
    auto* n = static_cast<TempNode*>(node);
    for (unsigned i = 0; i < count && i < 2; ++i) n->child[i] = static_cast<TempNode*>(children[i]);
}

void set_bounds(void* node, const RTCBounds** bounds, unsigned int count, void*) {
    auto* n = static_cast<TempNode*>(node);
    for (unsigned i = 0; i < count && i < 2; ++i) n->bounds[i] = *bounds[i];
}

void* create_leaf(RTCThreadLocalAllocator alloc, const RTCBuildPrimitive* prims, size_t count, void*) {
    void* mem = rtcThreadLocalAlloc(alloc, sizeof(TempNode), 16);
    auto* n = new (mem) TempNode();
    n->leaf = true;
    n->count = uint32_t(count);
    n->prims = static_cast<uint32_t*>(rtcThreadLocalAlloc(alloc, sizeof(uint32_t) * std::max<size_t>(count, 1), 16));
    for (size_t i = 0; i < count; ++i) n->prims[i] = prims[i].primID;
    return n;
}

void set_box(BvhNode& n, const RTCBounds& b) {
    n.lo[0] = b.lower_x, n.lo[1] = b.lower_y, n.lo[2] = b.lower_z;
    n.hi[0] = b.upper_x, n.hi[1] = b.upper_y, n.hi[2] = b.upper_z;
}

// Writes `t` into out.nodes[slot] (its box already set by the parent), children adjacent.
void flatten(const TempNode* t, size_t slot, Bvh& out) {
    if (t->leaf) {
        out.nodes[slot].first = uint32_t(out.prims.size());
        out.nodes[slot].count = t->count;
        out.prims.insert(out.prims.end(), t->prims, t->prims + t->count);
        return;
    }
    const size_t left = out.nodes.size();
    out.nodes.emplace_back();
    out.nodes.emplace_back();
    out.nodes[slot].first = uint32_t(left);
    out.nodes[slot].count = 0;
    set_box(out.nodes[left], t->bounds[0]);
    set_box(out.nodes[left + 1], t->bounds[1]);
    flatten(t->child[0], left, out);
    flatten(t->child[1], left + 1, out);
}

}  // namespace

Bvh build_bvh(const Mesh& mesh, uint32_t max_leaf_size) {
    Bvh out;
    const size_t n = mesh.triangles.size();
    std::vector<RTCBuildPrimitive> prims(n);
    RTCBounds root{};
    root.lower_x = root.lower_y = root.lower_z = 1e30f;
    root.upper_x = root.upper_y = root.upper_z = -1e30f;
    for (size_t i = 0; i < n; ++i) {
        const auto& t = mesh.triangles[i];
        RTCBuildPrimitive& p = prims[i];
        const auto& a = mesh.vertices[t[0]];
        const auto& b = mesh.vertices[t[1]];
        const auto& c = mesh.vertices[t[2]];
        p.lower_x = std::min({a.x(), b.x(), c.x()});
        p.lower_y = std::min({a.y(), b.y(), c.y()});
        p.lower_z = std::min({a.z(), b.z(), c.z()});
        p.upper_x = std::max({a.x(), b.x(), c.x()});
        p.upper_y = std::max({a.y(), b.y(), c.y()});
        p.upper_z = std::max({a.z(), b.z(), c.z()});
        p.geomID = 0;
        p.primID = unsigned(i);
        root.lower_x = std::min(root.lower_x, p.lower_x);
        root.lower_y = std::min(root.lower_y, p.lower_y);
        root.lower_z = std::min(root.lower_z, p.lower_z);
        root.upper_x = std::max(root.upper_x, p.upper_x);
        root.upper_y = std::max(root.upper_y, p.upper_y);
        root.upper_z = std::max(root.upper_z, p.upper_z);
    }
    out.nodes.emplace_back();
    if (n == 0) {
        set_box(out.nodes[0], RTCBounds{0, 0, 0, 0, 0, 0, 0, 0});
        out.nodes[0].count = 0;
        out.nodes[0].first = 0;
        // An empty leaf: mark it as a leaf with no prims by pointing past the (empty) prim array.
        return out;
    }
    set_box(out.nodes[0], root);

    RTCBVH bvh = rtcNewBVH(embree_device());
    RTCBuildArguments args = rtcDefaultBuildArguments();
    args.byteSize = sizeof(args);
    args.buildFlags = RTC_BUILD_FLAG_NONE;
    args.buildQuality = RTC_BUILD_QUALITY_MEDIUM;  // SAH binning, no spatial splits
    args.maxBranchingFactor = 2;
    args.maxDepth = 64;
    args.sahBlockSize = 1;
    args.minLeafSize = 1;
    args.maxLeafSize = std::max<uint32_t>(1, max_leaf_size);
    args.traversalCost = 1.0f;
    args.intersectionCost = 1.0f;
    args.bvh = bvh;
    args.primitives = prims.data();
    args.primitiveCount = n;
    args.primitiveArrayCapacity = prims.size();
    args.createNode = create_node;
    args.setNodeChildren = set_children;
    args.setNodeBounds = set_bounds;
    args.createLeaf = create_leaf;
    args.splitPrimitive = nullptr;
    args.buildProgress = nullptr;
    args.userPtr = nullptr;
    TempNode* root_node = nullptr;
    embree_single_threaded([&] { root_node = static_cast<TempNode*>(rtcBuildBVH(&args)); });
    if (!root_node) {
        rtcReleaseBVH(bvh);
        throw std::runtime_error("Embree BVH build failed");
    }
    out.nodes.reserve(2 * n);
    out.prims.reserve(n);
    flatten(root_node, 0, out);
    rtcReleaseBVH(bvh);
    return out;
}

}  // namespace cadmate
