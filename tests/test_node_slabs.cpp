// Per-node slabs (hd_geometry.hpp NodeSlab) and the three BVH queries that prune with them:
// the slabs must bound every vertex under their node, and each query must give exactly the
// answer it gives without slabs (the same view with `slabs` cleared) and the answer of a
// brute-force loop over every triangle, on random query triangles and points near curved
// walls, where the slabs prune most.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <vector>

#include "core/rng.hpp"
#include "mesh_builders.hpp"
#include "near_surface_triangles.hpp"
#include "sweep/hd/hd_queries.hpp"
#include "sweep/part_geometry.hpp"

using namespace cadmate;

namespace {

std::vector<std::shared_ptr<const PartGeometry>> curved_parts() {
    return {build_part_geometry(test_meshes::tube(0.3, 0.1, 0.6, 48)),
            build_part_geometry(test_meshes::plate_with_hole(0.8, 0.2, 0.15, 64)),
            build_part_geometry(test_meshes::cylinder(0.12, 0.5, 40, test_meshes::Polygon::Inscribed))};
}

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

}  // namespace

TEST(NodeSlabs, BoundEveryVertexUnderTheirNode) {
    for (const auto& g : curved_parts()) {
        ASSERT_EQ(g->slabs.size(), g->bvh.nodes.size());
        size_t kept = 0;
        for (size_t k = 0; k < g->slabs.size(); ++k) {
            const hd::NodeSlab& s = g->slabs[k];
            if (hd::is_zero(s.axis)) continue;
            ++kept;
            EXPECT_NEAR(hd::norm(s.axis), 1.0, 1e-12);
            std::vector<uint32_t> stack{uint32_t(k)};
            while (!stack.empty()) {
                const BvhNode& n = g->bvh.nodes[stack.back()];
                stack.pop_back();
                if (!n.leaf()) {
                    stack.push_back(n.first);
                    stack.push_back(n.first + 1);
                    continue;
                }
                for (uint32_t i = n.first; i < n.first + n.count; ++i)
                    for (uint32_t vi : g->tri[g->bvh.prims[i]]) {
                        const double p = hd::dot(to_hd(g->v[vi]), s.axis);
                        EXPECT_GE(p, s.lo);
                        EXPECT_LE(p, s.hi);
                    }
            }
        }
        EXPECT_GT(kept, g->bvh.nodes.size() / 8) << "curved walls should keep many slabs";
    }
}

TEST(NodeSlabs, QueriesMatchBruteForceAndTheSlablessView) {
    Rng rng(20261217);
    constexpr double tau = 1e-9;  // the pair test's margin (kSeparationTau)
    size_t touching_pairs = 0, disjoint_near = 0;
    for (const auto& g : curved_parts()) {
        const hd::GeomView with = view(*g);
        hd::GeomView without = with;
        without.slabs = nullptr;
        ASSERT_NE(with.slabs, nullptr);
        for (int trial = 0; trial < 400; ++trial) {
            hd::V3 q[3];
            test_meshes::near_surface_triangle(*g, rng, {-0.03, 0.03, trial % 2 ? 0.02 : 0.15, 0.5, 0.05}, q);
            // Brute force: every triangle the separating-axis test cannot prove disjoint, and
            // the least distance to the others.
            std::vector<uint32_t> expect;
            double expect_dist = 1e300;
            for (uint32_t i = 0; i < with.num_tri; ++i) {
                const hd::V3 s[3] = {hd::vert(with, i, 0), hd::vert(with, i, 1), hd::vert(with, i, 2)};
                if (!hd::triangles_separated(q, s, tau)) {
                    expect.push_back(i);
                } else {
                    expect_dist = std::min(expect_dist, hd::disjoint_triangle_distance(q, s));
                }
            }
            if (!expect.empty()) expect_dist = 0;
            touching_pairs += expect.size();
            disjoint_near += expect.empty() && expect_dist < 0.03;

            std::vector<uint32_t> got(with.num_tri);
            uint32_t count = 0;
            ASSERT_TRUE(hd::triangles_touching(with, q[0], q[1], q[2], tau, got.data(), &count, with.num_tri));
            got.resize(count);
            std::sort(got.begin(), got.end());
            EXPECT_EQ(got, expect) << "trial " << trial;

            for (double cap : {1e300, 0.05, 0.005}) {
                const double a = hd::surface_distance_to_triangle(with, q[0], q[1], q[2], cap, tau);
                const double b = hd::surface_distance_to_triangle(without, q[0], q[1], q[2], cap, tau);
                EXPECT_TRUE(same_bits(a, b)) << a << " vs " << b;
                EXPECT_NEAR(a, std::min(expect_dist, cap), 1e-12);
            }

            const hd::V3 x = q[trial % 3];
            double brute = 1e300;
            for (uint32_t i = 0; i < with.num_tri; ++i)
                brute = std::min(brute, hd::point_triangle_distance(x, hd::vert(with, i, 0), hd::vert(with, i, 1),
                                                                    hd::vert(with, i, 2)));
            for (double cap : {1e300, 0.04}) {
                const hd::Hit a = hd::closest_point(with, x, cap), b = hd::closest_point(without, x, cap);
                EXPECT_EQ(a.tri, b.tri);
                EXPECT_TRUE(same_bits(a.dist, b.dist));
                if (brute <= cap) EXPECT_EQ(a.dist, brute);
                else EXPECT_EQ(a.tri, UINT32_MAX);
            }
        }
    }
    // The workload must exercise both outcomes.
    EXPECT_GT(touching_pairs, 100u);
    EXPECT_GT(disjoint_near, 20u);
}
