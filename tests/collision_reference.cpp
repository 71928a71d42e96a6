// Brute-force SPEC 5 reference (see collision_reference.hpp for the sampling contract).
#include "collision_reference.hpp"

#include <tbb/parallel_for.h>
#include <tbb/parallel_invoke.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <map>

namespace cadmate::ref {
namespace {

double point_segment_distance(const Vec3& x, const Vec3& a, const Vec3& b) {
    const Vec3 ab = b - a;
    const double len2 = ab.squaredNorm();
    const double t = len2 > 0 ? std::clamp((x - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
    return (x - (a + t * ab)).norm();
}

void atomic_max(std::atomic<double>& target, double value) {
    double cur = target.load(std::memory_order_relaxed);
    while (value > cur && !target.compare_exchange_weak(cur, value, std::memory_order_relaxed)) {
    }
}

bool boxes_disjoint(const Vec3& lo, const Vec3& hi, const Aabb& b) {
    return (hi.array() < b.lo.array()).any() || (lo.array() > b.hi.array()).any();
}

// Upper bound of d_X over a ball of radius rho around y (d_X is at most the distance to the
// surface, <= u + rho; and on a surface of integer winding number a point outside X at
// distance u from the surface has an all-outside ball of radius u around it, which a surface
// with a boundary need not have: its inside region also ends at the 0.5 level set across a hole).
double depth_bound(const PlacedMesh& X, const Vec3& y, double rho, double best) {
    const double u = surface_distance(X, y);
    if (u + rho <= best || !X.integer_winding) return u + rho;  // the winding number is not needed
    return inside(X, y) ? u + rho : std::max(0.0, rho - u);
}

// d_X(x), or any value <= best when d_X(x) <= best (saves the winding number).
double depth_above(const PlacedMesh& X, const Vec3& x, double best) {
    const double u = surface_distance(X, x);
    if (u <= best) return u;
    return inside(X, x) ? u : 0.0;
}

// One triangle's barycentric grid: points a + (i/n)(b - a) + (j/n)(c - a), i + j <= n.
struct TriangleGrid {
    Vec3 a, e1, e2;
    int n;
    Vec3 at(double i, double j) const { return a + (i / n) * e1 + (j / n) * e2; }
};

struct SurfaceSearch {
    const PlacedMesh& B;
    std::atomic<double>& best;
    std::atomic<uint64_t>& evaluations;

    void run(const TriangleGrid& g, int i0, int i1, int j0, int j1) const {
        if (i0 + j0 > g.n) return;  // the whole index rectangle is past the triangle's far edge
        const Vec3 corners[4] = {g.at(i0, j0), g.at(i1, j0), g.at(i0, j1), g.at(i1, j1)};
        Vec3 lo = corners[0], hi = corners[0];
        for (const Vec3& c : corners) lo = lo.cwiseMin(c), hi = hi.cwiseMax(c);
        if (boxes_disjoint(lo, hi, B.box)) return;  // all outside B's box, so outside B
        if ((i1 - i0 + 1) * (j1 - j0 + 1) <= 4) {
            for (int i = i0; i <= i1; ++i)
                for (int j = j0; j <= j1 && i + j <= g.n; ++j) {
                    evaluations.fetch_add(1, std::memory_order_relaxed);
                    atomic_max(best, depth_above(B, g.at(i, j), best.load(std::memory_order_relaxed)));
                }
            return;
        }
        // The samples lie in the parallelogram spanned by the corners: within rho of y.
        const Vec3 y = g.at(0.5 * (i0 + i1), 0.5 * (j0 + j1));
        double rho = 0;
        for (const Vec3& c : corners) rho = std::max(rho, (c - y).norm());
        const double b = best.load(std::memory_order_relaxed);
        if (depth_bound(B, y, rho, b) <= b) return;
        if (i1 - i0 >= j1 - j0) {
            const int m = (i0 + i1) / 2;
            run(g, i0, m, j0, j1);
            run(g, m + 1, i1, j0, j1);
        } else {
            const int m = (j0 + j1) / 2;
            run(g, i0, i1, j0, m);
            run(g, i0, i1, m + 1, j1);
        }
    }
};

struct VolumeGrid {
    Vec3 lo, step;
    Vec3 at(double i, double j, double k) const { return lo + Vec3(i * step.x(), j * step.y(), k * step.z()); }
};

struct VolumeSearch {
    const PlacedMesh& A;
    const PlacedMesh& B;
    const VolumeGrid& g;
    std::atomic<double>& best;
    std::atomic<uint64_t>& evaluations;

    void run(std::array<int, 3> lo, std::array<int, 3> hi) const {
        const long count = long(hi[0] - lo[0] + 1) * (hi[1] - lo[1] + 1) * (hi[2] - lo[2] + 1);
        if (count <= 8) {
            for (int i = lo[0]; i <= hi[0]; ++i)
                for (int j = lo[1]; j <= hi[1]; ++j)
                    for (int k = lo[2]; k <= hi[2]; ++k) {
                        const Vec3 x = g.at(i, j, k);
                        evaluations.fetch_add(1, std::memory_order_relaxed);
                        const double b = best.load(std::memory_order_relaxed);
                        const double dA = depth_above(A, x, b);
                        if (dA <= b) continue;
                        atomic_max(best, std::min(dA, depth_above(B, x, b)));
                    }
            return;
        }
        const Vec3 p0 = g.at(lo[0], lo[1], lo[2]), p1 = g.at(hi[0], hi[1], hi[2]);
        const Vec3 y = 0.5 * (p0 + p1);
        const double rho = 0.5 * (p1 - p0).norm();
        const double b = best.load(std::memory_order_relaxed);
        if (depth_bound(A, y, rho, b) <= b || depth_bound(B, y, rho, b) <= b) return;
        int axis = 0;
        for (int d = 1; d < 3; ++d)
            if (hi[d] - lo[d] > hi[axis] - lo[axis]) axis = d;
        const int m = (lo[axis] + hi[axis]) / 2;
        std::array<int, 3> hi_left = hi, lo_right = lo;
        hi_left[axis] = m;
        lo_right[axis] = m + 1;
        if (count > 32768)
            tbb::parallel_invoke([&] { run(lo, hi_left); }, [&] { run(lo_right, hi); });
        else {
            run(lo, hi_left);
            run(lo_right, hi);
        }
    }
};

}  // namespace

PlacedMesh place(const Mesh& mesh, const Pose& pose) {
    const RigidTransform T = pose_transform(pose);
    PlacedMesh m;
    m.v.reserve(mesh.vertices.size());
    for (const auto& p : mesh.vertices) {
        m.v.push_back(T.apply(p.cast<double>()));
        m.box.extend(m.v.back());
    }
    m.tri = mesh.triangles;
    std::map<std::pair<uint32_t, uint32_t>, int> walks;  // directed edge (lo, hi): +1 lo -> hi, -1 back
    for (const auto& t : m.tri) {
        Aabb b;
        for (uint32_t k : t) b.extend(m.v[k]);
        m.tri_box.push_back(b);
        for (int k = 0; k < 3; ++k) {
            const uint32_t a = t[k], c = t[(k + 1) % 3];
            walks[{std::min(a, c), std::max(a, c)}] += a < c ? 1 : -1;
        }
    }
    m.integer_winding = std::all_of(walks.begin(), walks.end(), [](const auto& e) { return e.second == 0; });
    return m;
}

double point_triangle_distance(const Vec3& x, const Vec3& a, const Vec3& b, const Vec3& c) {
    const Vec3 n = (b - a).cross(c - a);
    const double n2 = n.squaredNorm();
    if (n2 > 0) {
        const Vec3 q = x - ((x - a).dot(n) / n2) * n;  // projection onto the plane
        const bool in = (b - a).cross(q - a).dot(n) >= 0 && (c - b).cross(q - b).dot(n) >= 0 &&
                        (a - c).cross(q - c).dot(n) >= 0;
        if (in) return (x - q).norm();
    }
    return std::min({point_segment_distance(x, a, b), point_segment_distance(x, b, c), point_segment_distance(x, c, a)});
}

double surface_distance(const PlacedMesh& m, const Vec3& x) {
    double d = 1e300;
    for (size_t i = 0; i < m.tri.size(); ++i) {
        // A triangle's box is no farther than the triangle: skipping boxes at >= d is exact.
        const Vec3 out = (m.tri_box[i].lo - x).cwiseMax(x - m.tri_box[i].hi).cwiseMax(0.0);
        if (out.squaredNorm() >= d * d) continue;
        const auto& t = m.tri[i];
        d = std::min(d, point_triangle_distance(x, m.v[t[0]], m.v[t[1]], m.v[t[2]]));
    }
    return d;
}

double winding_number(const PlacedMesh& m, const Vec3& x) {
    double omega = 0;
    for (const auto& t : m.tri) {
        const Vec3 a = m.v[t[0]] - x, b = m.v[t[1]] - x, c = m.v[t[2]] - x;
        const double la = a.norm(), lb = b.norm(), lc = c.norm();
        // Van Oosterom & Strackee (1983): tan(Omega / 2) = num / den.
        const double num = a.dot(b.cross(c));
        const double den = la * lb * lc + a.dot(b) * lc + b.dot(c) * la + c.dot(a) * lb;
        omega += 2.0 * std::atan2(num, den);
    }
    return omega / (4.0 * M_PI);
}

bool inside(const PlacedMesh& m, const Vec3& x) { return winding_number(m, x) >= 0.5; }

double depth(const PlacedMesh& m, const Vec3& x) { return inside(m, x) ? surface_distance(m, x) : 0.0; }

Measures surface_penetration(const PlacedMesh& A, const PlacedMesh& B, const SampleOptions& opt) {
    std::vector<TriangleGrid> grids;
    Measures out;
    for (const auto& t : A.tri) {
        const Vec3 a = A.v[t[0]], b = A.v[t[1]], c = A.v[t[2]];
        const double L = std::max({(b - a).norm(), (c - b).norm(), (a - c).norm()});
        int n = 1;
        while (L / n > opt.h) n *= 2;
        out.P_err = std::max(out.P_err, L / n);
        grids.push_back({a, b - a, c - a, n});
    }
    std::atomic<double> best{0.0};
    std::atomic<uint64_t> evaluations{0};
    const SurfaceSearch search{B, best, evaluations};
    tbb::parallel_for(size_t(0), grids.size(), [&](size_t i) { search.run(grids[i], 0, grids[i].n, 0, grids[i].n); });
    out.P = best.load();
    out.evaluations = evaluations.load();
    return out;
}

Measures measure(const PlacedMesh& A, const PlacedMesh& B, const SampleOptions& opt) {
    const Measures ab = surface_penetration(A, B, opt), ba = surface_penetration(B, A, opt);
    Measures out;
    out.P = std::max(ab.P, ba.P);
    out.P_err = std::max(ab.P_err, ba.P_err);
    out.evaluations = ab.evaluations + ba.evaluations;

    Aabb overlap;
    overlap.lo = A.box.lo.cwiseMax(B.box.lo);
    overlap.hi = A.box.hi.cwiseMin(B.box.hi);
    if (overlap.empty()) return out;  // min(d_A, d_B) = 0 everywhere
    VolumeGrid g{overlap.lo, Vec3::Zero()};
    std::array<int, 3> hi{};
    for (int d = 0; d < 3; ++d) {
        const double len = overlap.hi[d] - overlap.lo[d];
        hi[d] = len > 0 ? int(std::ceil(len / opt.grid)) : 0;
        g.step[d] = hi[d] > 0 ? len / hi[d] : 0.0;
    }
    out.D_err = 0.5 * g.step.norm();
    std::atomic<double> best{0.0};
    std::atomic<uint64_t> evaluations{0};
    VolumeSearch{A, B, g, best, evaluations}.run({0, 0, 0}, hi);
    out.D = best.load();
    out.evaluations += evaluations.load();
    return out;
}

}  // namespace cadmate::ref
