// The winding number's gradient bound for surfaces whose winding number is not an integer
// (hd::winding_gradient_bound over PartGeometry::boundary, the unbalanced edges) and the
// outside certificate built on it (hd::off_surface_ball_outside), against exact winding
// numbers (winding_number_exact: a solid angle per triangle, no hierarchy).
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <iostream>
#include <map>
#include <string>
#include <vector>

#include "core/rng.hpp"
#include "inside_test_util.hpp"
#include "mesh_builders.hpp"
#include "sweep/hd/hd_queries.hpp"
#include "sweep/part_geometry.hpp"
#include "sweep/surface_queries.hpp"

using namespace cadmate;
using namespace cadmate::test_meshes;

namespace {

// A unit cube whose faces are n x n grids of quads (n a power of two: the grid coordinates
// are exact floats, so the faces share their edge vertices), with the quads listed in `holes`
// (face index 0..5, then i, j) left out: an open surface whose boundary is the holes' rims.
Mesh gridded_cube_with_holes(int n, const std::vector<std::array<int, 3>>& holes) {
    Mesh m;
    std::map<std::array<float, 3>, uint32_t> index;
    const auto vertex = [&](const Eigen::Vector3f& p) {
        const auto [it, added] = index.try_emplace({p.x(), p.y(), p.z()}, uint32_t(m.vertices.size()));
        if (added) m.vertices.push_back(p);
        return it->second;
    };
    for (int f = 0; f < 6; ++f) {
        const int axis = f / 2;
        const float side = f % 2 ? 0.5f : -0.5f;
        for (int i = 0; i < n; ++i)
            for (int j = 0; j < n; ++j) {
                if (std::find(holes.begin(), holes.end(), std::array<int, 3>{f, i, j}) != holes.end()) continue;
                uint32_t q[4];
                const int di[4] = {0, 1, 1, 0}, dj[4] = {0, 0, 1, 1};
                for (int k = 0; k < 4; ++k) {
                    Eigen::Vector3f p;
                    p[axis] = side;
                    p[(axis + 1) % 3] = -0.5f + float(i + di[k]) / float(n);
                    p[(axis + 2) % 3] = -0.5f + float(j + dj[k]) / float(n);
                    q[k] = vertex(p);
                }
                // (axis + 1, axis + 2) is right-handed with the axis: counter-clockwise seen
                // from +axis, so the -axis face takes the other winding.
                if (f % 2) detail::quad(m, q[0], q[1], q[2], q[3]);
                else detail::quad(m, q[0], q[3], q[2], q[1]);
            }
    }
    return m;
}

Mesh one_triangle() {
    Mesh m;
    m.vertices = {{0, 0, 0}, {1, 0, 0}, {0.2f, 0.8f, 0.1f}};
    m.triangles = {{0, 1, 2}};
    return m;
}

// The same triangle listed twice: each edge walked twice the same way (multiplicity 2).
Mesh doubled_triangle() {
    Mesh m = one_triangle();
    m.triangles.push_back(m.triangles[0]);
    return m;
}

// A triangle and its reverse: a zero-thickness sheet whose edges balance.
Mesh two_faced_sheet() {
    Mesh m = one_triangle();
    m.triangles.push_back({0, 2, 1});
    return m;
}

struct Open {
    std::string name;
    Mesh mesh;
};

std::vector<Open> open_surfaces() {
    return {{"one triangle", one_triangle()},
            {"doubled triangle", doubled_triangle()},
            {"cube with a hole", gridded_cube_with_holes(8, {{5, 3, 4}})},
            {"cube with two holes", gridded_cube_with_holes(8, {{1, 2, 2}, {2, 5, 6}})},
            {"cube with a face half missing", [] {
                 Mesh m = box(1, 1, 1);
                 m.triangles.pop_back();
                 return m;
             }()}};
}

// Whether the closed segment p q meets the closed triangle (a, b, c), conservatively: a
// segment in the triangle's plane, or one that passes within 1e-9 (relative) of its
// boundary, counts as meeting it.
bool segment_meets_triangle(const Vec3& p, const Vec3& q, const Vec3& a, const Vec3& b, const Vec3& c) {
    const Vec3 n = (b - a).cross(c - a);
    const double scale = n.norm() * std::max({(b - a).norm(), (c - a).norm(), (q - p).norm(), 1.0});
    const double sp = n.dot(p - a), sq = n.dot(q - a);
    if (std::abs(sp) <= 1e-12 * scale && std::abs(sq) <= 1e-12 * scale) return true;
    if ((sp > 0 && sq > 0) || (sp < 0 && sq < 0)) return false;
    const Vec3 x = p + (sp / (sp - sq)) * (q - p);
    const double area = n.squaredNorm();
    const double u = (b - x).cross(c - x).dot(n) / area, v = (c - x).cross(a - x).dot(n) / area;
    const double w = 1.0 - u - v;
    return u >= -1e-9 && v >= -1e-9 && w >= -1e-9;
}

bool segment_meets_surface(const PartGeometry& g, const Vec3& p, const Vec3& q) {
    for (const auto& t : g.tri)
        if (segment_meets_triangle(p, q, g.v[t[0]], g.v[t[1]], g.v[t[2]])) return true;
    return false;
}

Vec3 random_unit(Rng& rng) {
    for (;;) {
        const Vec3 d(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1));
        if (d.squaredNorm() > 1e-4 && d.squaredNorm() <= 1) return d.normalized();
    }
}

}  // namespace

TEST(WindingGradient, BoundaryEdgesAreTheUnbalancedOnesWithTheirMultiplicity) {
    // Balanced surfaces: integer winding numbers, no boundary, a zero bound.
    for (const Mesh& m : {box(1, 1, 1), two_faced_sheet()}) {
        const auto g = build_part_geometry(m);
        EXPECT_TRUE(g->integer_winding);
        EXPECT_TRUE(g->boundary.empty());
        EXPECT_EQ(hd::winding_gradient_bound(view(*g), hd::V3{3, 0, 0}, 0.1), 0.0);
    }
    // One triangle: its three edges, weight length / (4 pi); listed twice: twice that.
    for (int copies = 1; copies <= 2; ++copies) {
        const Mesh m = copies == 1 ? one_triangle() : doubled_triangle();
        const auto g = build_part_geometry(m);
        EXPECT_FALSE(g->integer_winding);
        ASSERT_EQ(g->boundary.size(), 3u);
        double want = 0, got = 0;
        for (int k = 0; k < 3; ++k) want += copies * (g->v[(k + 1) % 3] - g->v[k]).norm() / (4 * M_PI);
        for (const auto& e : g->boundary) got += e.weight;
        EXPECT_NEAR(got, want, 1e-12) << copies << " copies";
    }
    // The gridded cube without holes is watertight (its faces share their rims' vertices);
    // a hole the size of one quad of its 8 x 8 grid leaves the rim: four edges of length 1/8.
    EXPECT_TRUE(build_part_geometry(gridded_cube_with_holes(8, {}))->closed);
    const auto g = build_part_geometry(gridded_cube_with_holes(8, {{5, 3, 4}}));
    ASSERT_EQ(g->boundary.size(), 4u);
    for (const auto& e : g->boundary) {
        EXPECT_NEAR(std::sqrt(hd::norm2(e.b - e.a)), 0.125, 1e-7);
        EXPECT_NEAR(e.weight, 0.125 / (4 * M_PI), 1e-8);
        EXPECT_NEAR(e.a.z, 0.5, 1e-7);  // on face 5, the +z face
    }
}

// Along a segment that crosses no triangle, the exact winding number changes by at most the
// segment's length times the bound of any ball holding it: tried at random balls (radius 1e-3
// to 0.3) around and inside five open surfaces, a boundary edge of multiplicity 2 among them.
// The largest ratio of change to bound shows the bound is not vacuous.
TEST(WindingGradient, BoundsTheChangeAlongSegmentsOffTheSurface) {
    for (const Open& s : open_surfaces()) {
        const auto g = build_part_geometry(s.mesh);
        const hd::GeomView v = view(*g);
        Rng rng(std::hash<std::string>{}(s.name));
        const Vec3 lo = g->box.lo - 0.3 * Vec3::Ones(), size = g->box.size() + 0.6 * Vec3::Ones();
        int compared = 0, unbounded = 0;
        double worst = 0;
        for (int trial = 0; trial < 300; ++trial) {
            const Vec3 c = lo + Vec3(rng.uniform() * size.x(), rng.uniform() * size.y(), rng.uniform() * size.z());
            const double rho = std::pow(10.0, rng.uniform(-3, std::log10(0.3)));
            const double grad = hd::winding_gradient_bound(v, to_hd(c), rho);
            if (grad >= 1e300) {
                ++unbounded;
                continue;
            }
            const double wc = winding_number_exact(*g, c);
            for (int k = 0; k < 6; ++k) {
                const Vec3 y = c + rho * std::cbrt(rng.uniform()) * random_unit(rng);
                if (segment_meets_surface(*g, c, y)) continue;
                const double change = std::abs(winding_number_exact(*g, y) - wc), allowed = (y - c).norm() * grad;
                ++compared;
                EXPECT_LE(change, allowed * (1 + 1e-9) + 1e-12)
                    << s.name << ": from (" << c.transpose() << ") to (" << y.transpose() << "), rho " << rho;
                if (allowed > 1e-9) worst = std::max(worst, change / allowed);
            }
        }
        EXPECT_GT(compared, 1000) << s.name;
        EXPECT_GT(unbounded, 0) << s.name << ": some balls reach the boundary";
        EXPECT_GT(worst, 0.05) << s.name << ": the bound is not vacuous";
        std::cout << "[ gradient ] " << s.name << ": " << compared << " segments, " << unbounded
                  << " balls on the boundary, largest change / bound " << worst << "\n";
    }
}

// The certificate as the pair test uses it: the hierarchical winding number at the centre
// of a ball near the surface, the bound over the ball, and the slack for the hierarchy's
// error. Wherever it certifies, every point of the ball that the centre reaches without
// crossing the surface has an exact winding number below 0.5; near the holes it refuses.
// Both bounds: the gradient's over the whole ball and its integral along segments from the
// centre (hd::winding_change_bound, which the pair test uses for balls around a centre).
TEST(WindingGradient, OutsideCertificateHoldsForExactWindingNumbers) {
    for (int integrated = 0; integrated < 2; ++integrated)
    for (const Open& s : open_surfaces()) {
        const auto g = build_part_geometry(s.mesh);
        const hd::GeomView v = view(*g);
        Rng rng(7 + std::hash<std::string>{}(s.name));
        const double diag = g->box.size().norm();
        int certified = 0, refused = 0, checked = 0;
        for (int trial = 0; trial < 400; ++trial) {
            const auto& t = g->tri[rng.next() % g->tri.size()];
            double a = rng.uniform(), b = rng.uniform();
            if (a + b > 1) a = 1 - a, b = 1 - b;
            const Vec3 p = g->v[t[0]] + a * (g->v[t[1]] - g->v[t[0]]) + b * (g->v[t[2]] - g->v[t[0]]);
            const Vec3 n = (g->v[t[1]] - g->v[t[0]]).cross(g->v[t[2]] - g->v[t[0]]).normalized();
            const Vec3 c = p + (rng.uniform() < 0.5 ? -1 : 1) * std::pow(10.0, rng.uniform(-3, -1)) * diag * n;
            const double rho = std::pow(10.0, rng.uniform(-3, -1)) * diag;
            const double w = hd::winding_number(v, to_hd(c));
            const double grad = integrated ? hd::winding_change_bound(v, to_hd(c), rho)
                                           : hd::winding_gradient_bound(v, to_hd(c), rho);
            if (!(w < 0.5) || !hd::off_surface_ball_outside(w, rho, grad)) {
                ++refused;
                continue;
            }
            ++certified;
            for (int k = 0; k < 8; ++k) {
                const Vec3 y = c + rho * std::cbrt(rng.uniform()) * random_unit(rng);
                if (segment_meets_surface(*g, c, y)) continue;
                ++checked;
                EXPECT_LT(winding_number_exact(*g, y), 0.5) << s.name << ": certified ball (" << c.transpose()
                                                             << ") radius " << rho << ", point (" << y.transpose() << ")";
            }
        }
        EXPECT_GT(certified, 50) << s.name;
        EXPECT_GT(refused, 50) << s.name;
        EXPECT_GT(checked, 200) << s.name;
    }
}

// The capped winding number (the hierarchical value plus the cone that closes the boundary
// chain, rounded, minus the cone: hd::capped_winding_number) against the every-triangle sum,
// at points near the open surfaces (offsets 1e-5 .. 1e-1 of the diagonal from a surface point,
// where the hierarchy's error is largest), near the window of a windowed cube (its 0.5 level
// set; bench/winding_number_error measures the same on the real open parts).
TEST(WindingGradient, CappedWindingNumberIsTheExactSum) {
    std::vector<Open> surfaces = open_surfaces();
    surfaces.push_back({"cube with a window", cube_with_window(1, 0.125)});
    for (const Open& s : surfaces) {
        const auto g = build_part_geometry(s.mesh);
        ASSERT_FALSE(g->integer_winding) << s.name;
        const hd::GeomView v = view(*g);
        Rng rng(11 + std::hash<std::string>{}(s.name));
        const double diag = g->box.size().norm();
        double worst = 0;
        for (int trial = 0; trial < 1500; ++trial) {
            const auto& t = g->tri[rng.next() % g->tri.size()];
            double a = rng.uniform(), b = rng.uniform();
            if (a + b > 1) a = 1 - a, b = 1 - b;
            const Vec3 p = g->v[t[0]] + a * (g->v[t[1]] - g->v[t[0]]) + b * (g->v[t[2]] - g->v[t[0]]);
            const Vec3 x = p + std::pow(10.0, rng.uniform(-5, -1)) * diag * random_unit(rng);
            const double exact = winding_number_exact(*g, x);
            worst = std::max(worst, std::abs(hd::capped_winding_number(v, to_hd(x)) - exact));
        }
        EXPECT_LT(worst, 1e-9) << s.name;
    }
}
