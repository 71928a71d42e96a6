// Shared by the inside-ness tests: meshes made from the builders' solids (inside out, two as
// one), brute-force distances, and the check that a part's inside() is the exact winding
// number's answer on probe points in and around it.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "core/rng.hpp"
#include "sweep/part_geometry.hpp"
#include "sweep/surface_queries.hpp"

namespace cadmate::inside_test {

inline Mesh inverted(Mesh m) {
    for (auto& t : m.triangles) std::swap(t[1], t[2]);
    return m;
}

// Two meshes as one; `b` shifted by `shift`.
inline Mesh merged(Mesh a, const Mesh& b, const Eigen::Vector3f& shift = Eigen::Vector3f::Zero()) {
    const uint32_t off = uint32_t(a.vertices.size());
    for (const auto& v : b.vertices) a.vertices.push_back(v + shift);
    for (const auto& t : b.triangles) a.triangles.push_back({t[0] + off, t[1] + off, t[2] + off});
    return a;
}

inline double brute_distance(const PartGeometry& g, const Vec3& p) {
    double best = 1e300;
    for (const auto& t : g.tri) best = std::min(best, point_triangle_distance(p, g.v[t[0]], g.v[t[1]], g.v[t[2]]));
    return best;
}

// Random points in and around the part, and points just off the surface along vertex
// pseudo-normals at several distances (where a shortcut that should not hold fails first).
inline std::vector<Vec3> probe_points(const PartGeometry& g, uint64_t seed, int random_count) {
    Rng rng(seed);
    const Vec3 lo = g.box.lo - 0.15 * g.box.size(), size = 1.3 * g.box.size();
    std::vector<Vec3> pts;
    for (int i = 0; i < random_count; ++i)
        pts.push_back(lo + Vec3(rng.uniform(0, 1) * size.x(), rng.uniform(0, 1) * size.y(), rng.uniform(0, 1) * size.z()));
    const double diag = g.box.size().norm();
    const size_t stride = std::max<size_t>(1, g.v.size() / 200);
    for (size_t i = 0; i < g.v.size(); i += stride) {
        const Vec3 n = g.vertex_normal[i].normalized();
        if (!n.allFinite()) continue;
        for (double off : {3e-3, 3e-2, 0.1}) {
            pts.push_back(g.v[i] + off * diag * n);
            pts.push_back(g.v[i] - off * diag * n);
        }
    }
    return pts;
}

// Every probe point off the surface gets the exact winding number's answer. Returns the
// number of points compared (so a caller can see the check was not vacuous).
inline size_t expect_inside_is_exact(const PartGeometry& g, const std::string& what, uint64_t seed, int random_count) {
    const double diag = g.box.size().norm();
    size_t compared = 0, wrong = 0;
    for (const Vec3& p : probe_points(g, seed, random_count)) {
        const double w = winding_number_exact(g, p);
        // On the surface the winding number jumps; the answer there is not the test's subject.
        if (std::abs(w - 0.5) < 0.05 || brute_distance(g, p) < 1e-7 * diag) continue;
        ++compared;
        if (inside(g, p) != (w >= 0.5)) {
            if (++wrong <= 3)
                ADD_FAILURE() << what << ": inside() at (" << p.transpose() << ") is " << inside(g, p)
                              << ", exact winding number " << w << " (shortcut " << (g.closed ? "on" : "off") << ")";
        }
    }
    EXPECT_EQ(wrong, 0u) << what << ": of " << compared << " points";
    return compared;
}

}  // namespace cadmate::inside_test
