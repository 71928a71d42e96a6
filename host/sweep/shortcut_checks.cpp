#include "sweep/shortcut_checks.hpp"

#include <oneapi/tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <numeric>

#include "sweep/hd/hd_queries.hpp"
#include "sweep/surface_queries.hpp"
#include "sweep/triangle_pair.hpp"

namespace cadmate {
namespace {

// How many vertex indices two triangles have in common (the crossing test's two halves split
// the pairs by it; two in common is an edge).
int common_vertices(const std::array<uint32_t, 3>& a, const std::array<uint32_t, 3>& b) {
    int n = 0;
    for (uint32_t i : a)
        for (uint32_t j : b) n += i == j;
    return n;
}

// Union-find with path halving over 0..n-1.
struct Groups {
    std::vector<uint32_t> parent;
    explicit Groups(size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0u); }
    uint32_t find(uint32_t x) {
        while (parent[x] != x) x = parent[x] = parent[parent[x]];
        return x;
    }
    void join(uint32_t a, uint32_t b) { parent[find(a)] = find(b); }
};

// f(x, y) for every two positions x < y in vertex v's fan whose triangles share an edge.
template <class F>
void for_each_edge_pair_in_fan(const PartGeometry& g, const VertexFans& fans, size_t v, F&& f) {
    const uint32_t s = fans.start[v], e = fans.start[v + 1];
    for (uint32_t x = s; x < e; ++x)
        for (uint32_t y = x + 1; y < e; ++y)
            if (common_vertices(g.tri[fans.tris[x]], g.tri[fans.tris[y]]) >= 2) f(x - s, y - s);
}

}  // namespace

bool is_sliver(const PartGeometry& g, size_t t) {
    const auto& tr = g.tri[t];
    const Vec3 e0 = g.v[tr[1]] - g.v[tr[0]], e1 = g.v[tr[2]] - g.v[tr[1]], e2 = g.v[tr[0]] - g.v[tr[2]];
    const double longest2 = std::max({e0.squaredNorm(), e1.squaredNorm(), e2.squaredNorm()});
    const double twice_area = e0.cross(-e2).norm();
    return !(twice_area > 1e-4 * longest2);
}

std::vector<char> sliver_triangles(const PartGeometry& g) {
    std::vector<char> sliver(g.tri.size());
    for (size_t t = 0; t < g.tri.size(); ++t) sliver[t] = is_sliver(g, t);
    return sliver;
}

VertexFans vertex_fans(const PartGeometry& g) {
    const size_t nv = g.v.size();
    VertexFans f;
    f.start.assign(nv + 1, 0);
    f.tris.resize(3 * g.tri.size());
    for (const auto& tr : g.tri)
        for (uint32_t i : tr) ++f.start[i + 1];
    for (size_t i = 0; i < nv; ++i) f.start[i + 1] += f.start[i];
    std::vector<uint32_t> fill(f.start.begin(), f.start.end() - 1);
    for (size_t t = 0; t < g.tri.size(); ++t)
        for (uint32_t i : g.tri[t]) f.tris[fill[i]++] = uint32_t(t);
    return f;
}

// The pseudo-normal sign is the winding number's only on a surface that does not cross
// itself (Baerentzen & Aanaes 2005 assume a manifold without self-intersections); a closed,
// consistently oriented mesh can still pass through itself, and sampled checks miss
// crossings that are small (furniture_bench/lamp Part_2: two pairs of triangles, and a
// point 0.1 outside the part read as inside). Two tests, both "not provably disjoint" by
// separating axes with the sweep's rounding margin: triangles that share no vertex (found
// through the BVH), and triangles that share exactly one (in that vertex's fan; below).
// Edge neighbours meet along their edge by construction; they overlap further only folded
// flat onto each other, where (consistently oriented) their normals cancel and the fold test
// of the build already leaves the edge to the winding number.
bool pairs_without_shared_vertex_cross(const PartGeometry& g) {
    const hd::GeomView gv = view(g);
    std::atomic<bool> crosses{false};
    tbb::parallel_for(uint32_t(0), gv.num_tri, [&](uint32_t t) {
        if (crosses.load(std::memory_order_relaxed)) return;
        const auto& a = g.tri[t];
        // Each pair once; pairs with a common vertex are the fan test's (or neighbours).
        const auto skip = [&](uint32_t u) { return u <= t || common_vertices(a, g.tri[u]) > 0; };
        hd::visit_triangles_touching(gv, gv.v[a[0]], gv.v[a[1]], gv.v[a[2]], hd::kSeparationTau, skip,
                                     [&](uint32_t) {
                                         crosses = true;
                                         return false;
                                     });
    });
    return crosses;
}

// Two triangles sharing only vertex v meet elsewhere iff the edge of one opposite v meets the
// other: off a common plane they meet on the planes' line through v, which leaves each
// triangle through its opposite edge; in a common plane, an overlap reaches one triangle's
// opposite edge into the other. Slivers are skipped: an opposite edge through v itself
// would always "meet", and their features are already left to the winding number.
bool fan_pairs_cross(const PartGeometry& g, const VertexFans& fans, const std::vector<char>& sliver) {
    const size_t nv = g.v.size();
    // Does the edge of t opposite v meet triangle u?
    const auto opposite_edge_meets = [&](uint32_t t, uint32_t u, uint32_t v) {
        const auto& tr = g.tri[t];
        const int k = tr[0] == v ? 0 : tr[1] == v ? 1 : 2;
        const Vec3 c[3] = {g.v[g.tri[u][0]], g.v[g.tri[u][1]], g.v[g.tri[u][2]]};
        return !segment_triangle_separated(g.v[tr[(k + 1) % 3]], g.v[tr[(k + 2) % 3]], c, hd::kSeparationTau);
    };
    std::atomic<bool> crosses{false};
    tbb::parallel_for(size_t(0), nv, [&](size_t v) {
        if (crosses.load(std::memory_order_relaxed)) return;
        for (uint32_t x = fans.start[v]; x < fans.start[v + 1]; ++x)
            for (uint32_t y = x + 1; y < fans.start[v + 1]; ++y) {
                const uint32_t t = fans.tris[x], u = fans.tris[y];
                if (sliver[t] || sliver[u]) continue;
                // Edge neighbours (or a duplicated triangle: never watertight) are not this test's.
                if (common_vertices(g.tri[t], g.tri[u]) != 1) continue;
                if (opposite_edge_meets(t, u, uint32_t(v)) || opposite_edge_meets(u, t, uint32_t(v))) {
                    crosses = true;
                    return;
                }
            }
    });
    return crosses;
}

bool surface_crosses_itself(const PartGeometry& g, const VertexFans& fans, const std::vector<char>& sliver) {
    return pairs_without_shared_vertex_cross(g) || fan_pairs_cross(g, fans, sliver);
}

std::vector<char> pinched_vertices(const PartGeometry& g, const VertexFans& fans) {
    std::vector<char> pinched(g.v.size(), 0);
    tbb::parallel_for(size_t(0), g.v.size(), [&](size_t v) {
        const uint32_t k = fans.start[v + 1] - fans.start[v];
        if (k < 2) return;
        Groups fan(k);
        for_each_edge_pair_in_fan(g, fans, v, [&](uint32_t x, uint32_t y) { fan.join(x, y); });
        uint32_t groups = 0;
        for (uint32_t x = 0; x < k; ++x) groups += fan.find(x) == x;
        pinched[v] = groups > 1;
    });
    return pinched;
}

std::vector<uint32_t> shell_of_triangles(const PartGeometry& g, const VertexFans& fans, uint32_t* shells) {
    const size_t nt = g.tri.size();
    Groups groups(nt);
    for (size_t v = 0; v < g.v.size(); ++v)
        for_each_edge_pair_in_fan(g, fans, v, [&](uint32_t x, uint32_t y) {
            groups.join(fans.tris[fans.start[v] + x], fans.tris[fans.start[v] + y]);
        });
    // Shells numbered by their first triangle, so the numbering is the mesh's, not the joins'.
    std::vector<uint32_t> id(nt, UINT32_MAX), shell(nt);
    uint32_t count = 0;
    for (size_t t = 0; t < nt; ++t) {
        uint32_t& root = id[groups.find(uint32_t(t))];
        if (root == UINT32_MAX) root = count++;
        shell[t] = root;
    }
    *shells = count;
    return shell;
}

bool shells_agree_with_winding_number(const PartGeometry& g, const VertexFans& fans, const std::vector<char>& sliver) {
    uint32_t shells = 0;
    const std::vector<uint32_t> shell = shell_of_triangles(g, fans, &shells);
    // Each shell's largest face that is not a sliver: the most room to probe beside it.
    std::vector<uint32_t> face(shells, UINT32_MAX);
    std::vector<double> twice_area(shells, 0.0);
    for (size_t t = 0; t < g.tri.size(); ++t) {
        if (sliver[t]) continue;
        const auto& tr = g.tri[t];
        const double a2 = (g.v[tr[1]] - g.v[tr[0]]).cross(g.v[tr[2]] - g.v[tr[0]]).norm();
        if (a2 > twice_area[shell[t]]) twice_area[shell[t]] = a2, face[shell[t]] = uint32_t(t);
    }
    const double floor = 1e-9 * g.box.size().norm();
    std::atomic<bool> agree{true};
    tbb::parallel_for(uint32_t(0), shells, [&](uint32_t s) {
        if (!agree.load(std::memory_order_relaxed)) return;
        const uint32_t t = face[s];
        if (t == UINT32_MAX) {
            agree = false;
            return;
        }
        const auto& tr = g.tri[t];
        const Vec3 a = g.v[tr[0]], b = g.v[tr[1]], c = g.v[tr[2]];
        const Vec3 centre = (a + b + c) / 3.0, n = g.normal[t];
        const double inradius = twice_area[s] / ((b - a).norm() + (c - b).norm() + (a - c).norm());
        // Off the centre by less than the inradius, the closest point is on the face unless
        // another surface is nearer: then closer in, down to a floor (a shell that touches
        // another there cannot be probed, and does not keep the shortcut).
        for (double h = 0.25 * inradius; h > floor; h *= 0.5) {
            const Vec3 out = centre + h * n, in = centre - h * n;
            const ClosestHit hit_out = closest_point(g, out), hit_in = closest_point(g, in);
            if (hit_out.tri != t || hit_in.tri != t) continue;
            const bool ok = inside_given_closest(g, out, hit_out) == (winding_number(g, out) >= 0.5) &&
                            inside_given_closest(g, in, hit_in) == (winding_number(g, in) >= 0.5);
            if (!ok) agree = false;
            return;
        }
        agree = false;
    });
    return agree;
}

}  // namespace cadmate
