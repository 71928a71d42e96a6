// Random query triangles near a part's surface, for tests of the queries and bounds that
// look at a patch beside the other part (tests/test_node_slabs.cpp, test_free_space_bound.cpp).
#pragma once

#include "core/rng.hpp"
#include "sweep/part_geometry.hpp"

namespace cadmate::test_meshes {

struct NearSurfaceShape {
    double offset_lo, offset_hi;  // offset along the face's normal (negative: inside)
    double size;                  // a vertex lies up to size * sqrt(3) from the centre
    double flat_share;            // share of triangles in the face's plane (else tilted)
    double min_scale;             // vertex distances scaled by uniform(min_scale, 1)
};

// A random triangle around a point of a random face of g, offset along the face's normal by
// uniform(offset_lo, offset_hi); returns the face's index.
inline size_t near_surface_triangle(const PartGeometry& g, Rng& rng, const NearSurfaceShape& s, hd::V3 out[3]) {
    const size_t t = size_t(rng.uniform(0, double(g.tri.size()) - 1e-9));
    const auto& tr = g.tri[t];
    double u = rng.uniform(0, 1), v = rng.uniform(0, 1);
    if (u + v > 1) u = 1 - u, v = 1 - v;
    const Vec3 n = g.normal[t];
    const Vec3 p = g.v[tr[0]] + u * (g.v[tr[1]] - g.v[tr[0]]) + v * (g.v[tr[2]] - g.v[tr[0]]) +
                   rng.uniform(s.offset_lo, s.offset_hi) * n;
    const bool flat = rng.uniform(0, 1) < s.flat_share;
    for (int k = 0; k < 3; ++k) {
        Vec3 d(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1));
        if (flat) d -= d.dot(n) * n;
        const Vec3 q = p + s.size * rng.uniform(s.min_scale, 1) * d;
        out[k] = hd::V3{q.x(), q.y(), q.z()};
    }
    return t;
}

}  // namespace cadmate::test_meshes
