// The CPU's chunk certificates: the shared proof with a thread-local cache.
#include "sweep/chunk_certificate.hpp"

#include <vector>

namespace cadmate {

namespace {

// One per thread, reused across tries: a new try bumps the stamp instead of clearing.
struct ThreadCache {
    std::vector<hd::SweptBox> node;
    std::vector<uint32_t> node_stamp;
    std::vector<hd::SweptTri> tri;
    std::vector<uint32_t> tri_stamp;
    uint32_t stamp = 0;

    hd::SweptCache for_part(const hd::GeomView& X) {
        if (node.size() < X.num_nodes) node.resize(X.num_nodes), node_stamp.resize(X.num_nodes, 0);
        if (tri.size() < X.num_tri) tri.resize(X.num_tri), tri_stamp.resize(X.num_tri, 0);
        if (++stamp == 0) {  // wrapped: no stale entry may carry the new stamp
            std::fill(node_stamp.begin(), node_stamp.end(), 0);
            std::fill(tri_stamp.begin(), tri_stamp.end(), 0);
            stamp = 1;
        }
        return {node.data(), node_stamp.data(), tri.data(), tri_stamp.data(), stamp};
    }
};

}  // namespace

bool surfaces_shallow_over_chunk(const hd::GeomView& X, const hd::GeomView& Y, const ChunkMotion& m, double eps) {
    thread_local ThreadCache cache;
    hd::SweptCache c = cache.for_part(X);
    return hd::surfaces_shallow_over_chunk(X, Y, m, eps, &c);
}

bool chunk_walk_holds(int direction, const hd::GeomView& X, const hd::GeomView& Y, const ChunkMotion& m, double eps,
                      hd::WalkEntry from) {
    return hd::run_chunk_walk(direction, X, Y, m, eps, from);
}

}  // namespace cadmate
