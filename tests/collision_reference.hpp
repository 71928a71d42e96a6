// Brute-force reference for SPEC 5's collision measures, for tests only. It shares no code
// with host/sweep (only Mesh and pose_transform): exact point-triangle distances, the exact
// generalised winding number (Van Oosterom-Strackee solid angles summed over every
// triangle), and dense sampling.
//
// Sampling and its error (the contract the tests rely on):
// - d_X(x) (distance to X's surface if winding >= 0.5, else 0) is 1-Lipschitz for a closed
//   mesh, and so is min(d_A, d_B).
// - P is sampled on every triangle of both parts at the points of a barycentric grid with n
//   subdivisions, n a power of two with longest_edge / n <= h: it contains every vertex,
//   points along every edge at spacing <= h, and every surface point lies within h_eff =
//   max(longest_edge / n) <= h of a sample. Each sample is evaluated exactly, so the sampled
//   P is a lower bound and the true P lies in [P, P + P_err] with P_err = h_eff.
// - D is sampled on a 3D grid (spacing <= grid on each axis, end points included) over the
//   overlap of the two world bounding boxes (outside it min(d_A, d_B) = 0). The true D lies
//   in [D, D + D_err], D_err = the grid cell's half-diagonal.
// - Samples whose value provably cannot exceed the best found so far are skipped (a cell of
//   samples around y within radius rho has d_X <= dist(y, dX) + rho if y is inside X, and
//   <= max(0, rho - dist(y, dX)) if y is outside, on surfaces of integer winding number): the
//   result is exactly the maximum over all the samples, just faster.
// - On a surface with a boundary (a hole) d_X is not Lipschitz across the winding number's
//   0.5 level set spanning the hole: the brackets then hold except for inside regions of the
//   other surface narrower than the sample spacing. Samples outside the other part's box are
//   taken as outside it (true of closed surfaces and of the tests' open ones, whose level
//   sets lie within their boxes).
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "core/mesh.hpp"
#include "core/pose.hpp"

namespace cadmate::ref {

// A part at a pose, in world coordinates (double).
struct PlacedMesh {
    std::vector<Vec3> v;
    std::vector<std::array<uint32_t, 3>> tri;
    std::vector<Aabb> tri_box;  // per triangle (skips triangles farther than the nearest so far)
    Aabb box;
    // Every edge walked as often each way (vertex indices): the winding number is an integer
    // off the surface. Else the pruning of samples uses only the distance bound.
    bool integer_winding = true;
};

PlacedMesh place(const Mesh& mesh, const Pose& pose);

// Exact distance from x to the closed triangle (a, b, c): project x onto the triangle's
// plane; if the projection is inside, that is the closest point, else the closest point
// lies on one of the three edges (clamped segment projection). Degenerate triangles fall
// back to the edges.
double point_triangle_distance(const Vec3& x, const Vec3& a, const Vec3& b, const Vec3& c);
// Distance from x to the surface (min over all triangles).
double surface_distance(const PlacedMesh& m, const Vec3& x);
// Exact generalised winding number: sum of signed solid angles / (4 pi).
double winding_number(const PlacedMesh& m, const Vec3& x);
bool inside(const PlacedMesh& m, const Vec3& x);
// SPEC 5's d_X(x).
double depth(const PlacedMesh& m, const Vec3& x);

struct SampleOptions {
    double h = 0.005;     // surface sample spacing for P
    double grid = 0.005;  // volume grid spacing for D
};

struct Measures {
    double P = 0, D = 0;          // sampled (lower bounds of the true values)
    double P_err = 0, D_err = 0;  // true P in [P, P + P_err], true D in [D, D + D_err]
    uint64_t evaluations = 0;     // points evaluated (work counter)
    double lo() const { return P > D ? P : D; }  // true max(P, D) >= lo()
    double hi() const {                          // true max(P, D) <= hi()
        return P + P_err > D + D_err ? P + P_err : D + D_err;
    }
};

// sup over A's surface of d_B (one direction of P).
Measures surface_penetration(const PlacedMesh& A, const PlacedMesh& B, const SampleOptions& opt);
// Both directions of P, and D.
Measures measure(const PlacedMesh& A, const PlacedMesh& B, const SampleOptions& opt);

}  // namespace cadmate::ref
