#include "sweep/part_geometry.hpp"

#include <Eigen/Geometry>
#include <oneapi/tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <unordered_map>

#include "sweep/hd/hd_queries.hpp"
#include "sweep/surface_queries.hpp"
#include "sweep/shortcut_checks.hpp"

namespace cadmate {
namespace {

// Bottom-up winding moments: children before parents (children have larger indices).
void compute_moments(PartGeometry& g) {
    const size_t nn = g.bvh.nodes.size();
    g.moments.assign(nn, WindingMoment{});
    std::vector<double> area(nn, 0.0);
    for (size_t k = nn; k-- > 0;) {
        const BvhNode& n = g.bvh.nodes[k];
        WindingMoment& m = g.moments[k];
        m.centroid = Vec3::Zero();
        m.normal_area = Vec3::Zero();
        if (n.leaf()) {
            for (uint32_t i = n.first; i < n.first + n.count; ++i) {
                const auto& t = g.tri[g.bvh.prims[i]];
                const Vec3 na = 0.5 * (g.v[t[1]] - g.v[t[0]]).cross(g.v[t[2]] - g.v[t[0]]);
                const double a = na.norm();
                m.normal_area += na;
                m.centroid += a * (g.v[t[0]] + g.v[t[1]] + g.v[t[2]]) / 3.0;
                area[k] += a;
            }
        } else {
            for (uint32_t c = n.first; c < n.first + 2; ++c) {
                m.normal_area += g.moments[c].normal_area;
                m.centroid += area[c] * g.moments[c].centroid;
                area[k] += area[c];
            }
        }
        if (area[k] > 0) {
            m.centroid /= area[k];
        } else {
            m.centroid = Vec3(0.5 * (n.lo[0] + n.hi[0]), 0.5 * (n.lo[1] + n.hi[1]), 0.5 * (n.lo[2] + n.hi[2]));
        }
        // Radius about the centroid: the farthest box corner bounds every vertex below.
        double r2 = 0;
        for (int c = 0; c < 8; ++c) {
            const Vec3 corner((c & 1) ? n.hi[0] : n.lo[0], (c & 2) ? n.hi[1] : n.lo[1], (c & 4) ? n.hi[2] : n.lo[2]);
            r2 = std::max(r2, (corner - m.centroid).squaredNorm());
        }
        m.radius = std::sqrt(r2);
    }
}

// Per-node slabs along the node's area-weighted normal (needs the moments). Kept only where
// the slab is thinner than half the node box's smallest side: elsewhere the box prunes as
// well and the slab test would only cost time.
void compute_slabs(PartGeometry& g) {
    const size_t nn = g.bvh.nodes.size();
    g.slabs.assign(nn, hd::NodeSlab{hd::V3{0, 0, 0}, 0.0, 0.0});
    std::vector<uint32_t> stack;
    for (size_t k = 0; k < nn; ++k) {
        const BvhNode& n = g.bvh.nodes[k];
        const Vec3& na = g.moments[k].normal_area;
        if (!(na.norm() > 0)) continue;
        const Vec3 axis = na.normalized();
        double lo = 1e300, hi = -1e300;
        stack.assign(1, uint32_t(k));
        while (!stack.empty()) {
            const BvhNode& m = g.bvh.nodes[stack.back()];
            stack.pop_back();
            if (!m.leaf()) {
                stack.push_back(m.first);
                stack.push_back(m.first + 1);
                continue;
            }
            for (uint32_t i = m.first; i < m.first + m.count; ++i)
                for (uint32_t vi : g.tri[g.bvh.prims[i]]) {
                    // The same double vertices and dot product as the query's projections.
                    const double p = hd::dot(to_hd(g.v[vi]), to_hd(axis));
                    lo = std::min(lo, p);
                    hi = std::max(hi, p);
                }
        }
        const double side = std::min({n.hi[0] - n.lo[0], n.hi[1] - n.lo[1], n.hi[2] - n.lo[2]});
        if (hi - lo < 0.5 * double(side)) g.slabs[k] = hd::NodeSlab{to_hd(axis), lo, hi};
    }
}

// Centre of cell c (row-major: c = (i n + j) n + k) of an n^3 grid over the box lo + [0, size].
Vec3 grid_cell_centre(const Vec3& lo, const Vec3& size, int n, int c) {
    const int i = c / (n * n), j = (c / n) % n, k = c % n;
    return lo + Vec3((i + 0.5) / n * size.x(), (j + 0.5) / n * size.y(), (k + 0.5) / n * size.z());
}

// A few deep interior points (SPEC 5: enough to catch D > eps where P <= eps): the deepest
// points of a grid over the box, kept apart from each other.
void compute_deep_points(PartGeometry& g) {
    constexpr int kGrid = 14;
    constexpr size_t kKeep = 8;
    const Vec3 lo = g.box.lo, size = g.box.size();
    // Grid points in parallel (a part with few siblings builds on many cores); the sort
    // below is a total order, so the kept points do not depend on the threads.
    std::vector<char> in(kGrid * kGrid * kGrid, 0);
    std::vector<DeepPoint> at(in.size());
    tbb::parallel_for(0, kGrid * kGrid * kGrid, [&](int c) {
        const Vec3 p = grid_cell_centre(lo, size, kGrid, c);
        if (!inside(g, p)) return;
        in[size_t(c)] = 1;
        at[size_t(c)] = {p, closest_point(g, p).dist};
    });
    std::vector<DeepPoint> cand;
    for (size_t c = 0; c < in.size(); ++c)
        if (in[c]) cand.push_back(at[c]);
    std::sort(cand.begin(), cand.end(), [](const DeepPoint& a, const DeepPoint& b) {
        if (a.depth != b.depth) return a.depth > b.depth;
        return std::lexicographical_compare(a.p.data(), a.p.data() + 3, b.p.data(), b.p.data() + 3);
    });
    for (const DeepPoint& c : cand) {
        if (g.deep.size() >= kKeep) break;
        bool far = true;
        for (const DeepPoint& d : g.deep)
            if ((d.p - c.p).norm() < d.depth) far = false;
        if (far) g.deep.push_back(c);
    }
}

// A sampled safety net behind the exact tests of shortcut_checks.hpp (which decide; on the
// real set this grid has found nothing they miss, bench/RESULTS.md): the shortcut against the
// winding number at the centres of a grid around and inside the part; any disagreement turns
// the shortcut off.
void grid_check_inside(PartGeometry& g) {
    if (!g.closed) return;
    // The points in parallel: the answer is "any disagreement", whatever the order; once one
    // is found the rest are skipped.
    std::atomic<bool> disagree{false};
    constexpr int kGrid = 7;
    const Vec3 lo = g.box.lo - 0.1 * g.box.size(), size = 1.2 * g.box.size();
    tbb::parallel_for(0, kGrid * kGrid * kGrid, [&](int c) {
        if (disagree.load(std::memory_order_relaxed)) return;
        const Vec3 p = grid_cell_centre(lo, size, kGrid, c);
        const ClosestHit hit = closest_point(g, p);
        if (hit.dist < 1e-6) return;
        if (inside_given_closest(g, p, hit) != (winding_number(g, p) >= 0.5)) disagree = true;
    });
    if (disagree) g.closed = false;
}

// The boundary chain (mesh_topology's unbalanced edges) as the gradient bound and the capped
// winding number read it: each edge oriented the way it is walked more often, its multiplicity,
// and that times its length over 4 pi (hd::BoundaryEdge).
std::vector<hd::BoundaryEdge> boundary_edges(const PartGeometry& g, const MeshTopology& topo) {
    std::vector<hd::BoundaryEdge> out;
    out.reserve(topo.unbalanced.size());
    for (const auto& e : topo.unbalanced) {
        const Vec3& a = g.v[e.m > 0 ? e.a : e.b];
        const Vec3& b = g.v[e.m > 0 ? e.b : e.a];
        const double mult = std::abs(e.m);
        out.push_back({to_hd(a), to_hd(b), mult * (b - a).norm() / (4.0 * M_PI), mult});
    }
    return out;
}

// The boundary edges reordered along a Morton curve of their midpoints and cut into runs of
// kClusterEdges (hd::BoundaryCluster): nearby edges share a run, so a run's far field bounds
// their gradient together (hd::winding_gradient_bound).
constexpr size_t kClusterEdges = 8;
std::vector<hd::BoundaryCluster> cluster_boundary(std::vector<hd::BoundaryEdge>& edges) {
    std::vector<hd::BoundaryCluster> out;
    if (edges.empty()) return out;
    const auto midpoint = [](const hd::BoundaryEdge& e) { return Vec3(0.5 * (from_hd(e.a) + from_hd(e.b))); };
    std::vector<Vec3> mids;
    mids.reserve(edges.size());
    Aabb box;
    for (const auto& e : edges) box.extend(mids.emplace_back(midpoint(e)));
    const Vec3 size = box.hi - box.lo;
    const auto morton = [&](const Vec3& m) {
        uint64_t code = 0;
        uint32_t q[3];
        for (int k = 0; k < 3; ++k)
            q[k] = size[k] > 0 ? uint32_t(std::min(1023.0, 1024.0 * (m[k] - box.lo[k]) / size[k])) : 0u;
        for (int bit = 9; bit >= 0; --bit)
            for (int k = 0; k < 3; ++k) code = (code << 1) | ((q[k] >> bit) & 1u);
        return code;
    };
    std::vector<std::pair<uint64_t, size_t>> order;
    for (size_t i = 0; i < edges.size(); ++i) order.push_back({morton(mids[i]), i});
    std::sort(order.begin(), order.end());
    std::vector<hd::BoundaryEdge> sorted;
    for (const auto& o : order) sorted.push_back(edges[o.second]);
    edges = std::move(sorted);
    for (size_t first = 0; first < edges.size(); first += kClusterEdges) {
        const size_t count = std::min(kClusterEdges, edges.size() - first);
        Vec3 centre = Vec3::Zero(), net = Vec3::Zero();
        double weight = 0;
        for (size_t i = first; i < first + count; ++i) {
            centre += midpoint(edges[i]);
            net += edges[i].mult * (from_hd(edges[i].b) - from_hd(edges[i].a));
            weight += edges[i].weight;
        }
        centre /= double(count);
        double radius = 0;
        for (size_t i = first; i < first + count; ++i)
            radius = std::max({radius, (from_hd(edges[i].a) - centre).norm(), (from_hd(edges[i].b) - centre).norm()});
        // (A hair more radius for the float rounding of the ends: the bound must hold.)
        out.push_back({to_hd(centre), radius * (1 + 1e-12) + 1e-12, net.norm() / (4.0 * M_PI), weight, uint32_t(first),
                       uint32_t(count)});
    }
    return out;
}

// The cone's apex: the mean of the boundary edges' ends (any point closes the chain; one near
// it keeps the cone's triangles small).
Vec3 cap_apex(const std::vector<hd::BoundaryEdge>& boundary) {
    Vec3 sum = Vec3::Zero();
    for (const auto& e : boundary) sum += from_hd(e.a) + from_hd(e.b);
    return boundary.empty() ? sum : Vec3(sum / (2.0 * boundary.size()));
}

}  // namespace

// view() hands PartGeometry's Eigen-typed arrays to the shared code as plain structs.
static_assert(sizeof(Vec3) == sizeof(hd::V3) && alignof(hd::V3) <= alignof(Vec3));
static_assert(sizeof(std::array<uint32_t, 3>) == sizeof(hd::Tri3));
static_assert(sizeof(WindingMoment) == sizeof(hd::Moment) && offsetof(WindingMoment, radius) == offsetof(hd::Moment, radius));
static_assert(sizeof(DeepPoint) == sizeof(hd::Deep) && offsetof(DeepPoint, depth) == offsetof(hd::Deep, depth));

hd::GeomView view(const PartGeometry& g) {
    hd::GeomView v;
    v.v = reinterpret_cast<const hd::V3*>(g.v.data());
    v.tri = reinterpret_cast<const hd::Tri3*>(g.tri.data());
    v.normal = reinterpret_cast<const hd::V3*>(g.normal.data());
    v.vertex_normal = reinterpret_cast<const hd::V3*>(g.vertex_normal.data());
    v.edge_normal = reinterpret_cast<const hd::V3*>(g.edge_normal.data());
    v.vertex_reliable = reinterpret_cast<const uint8_t*>(g.vertex_reliable.data());
    v.edge_reliable = reinterpret_cast<const uint8_t*>(g.edge_reliable.data());
    v.nodes = g.bvh.nodes.data();
    v.prims = g.bvh.prims.data();
    v.moments = reinterpret_cast<const hd::Moment*>(g.moments.data());
    v.slabs = g.slabs.size() == g.bvh.nodes.size() ? g.slabs.data() : nullptr;
    v.deep = reinterpret_cast<const hd::Deep*>(g.deep.data());
    v.boundary = g.boundary.data();
    v.num_boundary = uint32_t(g.boundary.size());
    v.boundary_weight = g.boundary_weight;
    v.clusters = g.boundary_clusters.empty() ? nullptr : g.boundary_clusters.data();
    v.num_clusters = uint32_t(g.boundary_clusters.size());
    v.cap_apex = to_hd(g.cap_apex);
    v.num_tri = uint32_t(g.tri.size());
    v.num_nodes = uint32_t(g.tri.empty() ? 0 : g.bvh.nodes.size());
    v.num_deep = uint32_t(g.deep.size());
    v.box_lo = to_hd(g.box.lo);
    v.box_hi = to_hd(g.box.hi);
    v.integer_winding = g.integer_winding;
    v.closed = g.closed;
    return v;
}

hd::Rigid to_hd(const RigidTransform& T) {
    hd::Rigid r;
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) r.R.m[3 * i + j] = T.R(i, j);
    r.t = to_hd(T.t);
    return r;
}

std::shared_ptr<const PartGeometry> build_part_geometry(const Mesh& mesh) {
    auto g = std::make_shared<PartGeometry>();
    g->v.reserve(mesh.vertices.size());
    for (const auto& p : mesh.vertices) g->v.push_back(p.cast<double>());
    g->tri = mesh.triangles;
    g->normal.reserve(g->tri.size());
    for (const auto& t : g->tri) {
        const Vec3 n = (g->v[t[1]] - g->v[t[0]]).cross(g->v[t[2]] - g->v[t[0]]);
        const double len = n.norm();
        g->normal.push_back(len > 0 ? Vec3(n / len) : Vec3::Zero());
    }
    g->box = mesh_bounds(mesh);
    const VertexFans fans = vertex_fans(*g);
    const std::vector<char> sliver = sliver_triangles(*g);
    {
        const MeshTopology topo = mesh_topology(mesh);
        g->integer_winding = topo.unbalanced.empty() && !g->tri.empty();
        if (!g->integer_winding) g->boundary = boundary_edges(*g, topo);
        g->boundary_clusters = cluster_boundary(g->boundary);
        for (const hd::BoundaryEdge& e : g->boundary) g->boundary_weight += e.weight;
        g->cap_apex = cap_apex(g->boundary);
        // The pseudo-normal theorem needs a 2-manifold: watertight, until the checks below say otherwise.
        g->closed = topo.closed() && topo.misoriented_edges == 0 && !g->tri.empty();
        // Pseudo-normals: angle-weighted at vertices, the two faces' sum along edges.
        g->vertex_normal.assign(g->v.size(), Vec3::Zero());
        std::vector<double> angle_sum(g->v.size(), 0.0);
        g->edge_normal.assign(3 * g->tri.size(), Vec3::Zero());
        std::unordered_map<uint64_t, Vec3> edge_sum;
        for (size_t t = 0; t < g->tri.size(); ++t) {
            const auto& tr = g->tri[t];
            for (int k = 0; k < 3; ++k) {
                const Vec3& p0 = g->v[tr[k]];
                const Vec3 e1 = g->v[tr[(k + 1) % 3]] - p0, e2 = g->v[tr[(k + 2) % 3]] - p0;
                const double den = e1.norm() * e2.norm();
                const double angle = den > 0 ? std::acos(std::clamp(e1.dot(e2) / den, -1.0, 1.0)) : 0.0;
                g->vertex_normal[tr[k]] += angle * g->normal[t];
                angle_sum[tr[k]] += angle;
                const uint32_t a = tr[k], b = tr[(k + 1) % 3];
                // try_emplace with an explicit zero: Eigen vectors are not zeroed by default.
                edge_sum.try_emplace((uint64_t(std::min(a, b)) << 32) | std::max(a, b), Vec3::Zero())
                    .first->second += g->normal[t];
            }
        }
        for (size_t t = 0; t < g->tri.size(); ++t)
            for (int k = 0; k < 3; ++k) {
                const uint32_t a = g->tri[t][k], b = g->tri[t][(k + 1) % 3];
                g->edge_normal[3 * t + k] = edge_sum[(uint64_t(std::min(a, b)) << 32) | std::max(a, b)];
            }
        // A sliver's normal is numerically arbitrary, and so is any pseudo-normal it feeds:
        // closest features touching one are decided by the winding number instead.
        std::unordered_map<uint64_t, char> edge_bad;
        g->vertex_reliable.assign(g->v.size(), 1);
        for (size_t t = 0; t < g->tri.size(); ++t) {
            const auto& tr = g->tri[t];
            if (!sliver[t]) continue;
            for (int k = 0; k < 3; ++k) {
                g->vertex_reliable[tr[k]] = 0;
                const uint32_t a = tr[k], b = tr[(k + 1) % 3];
                edge_bad[(uint64_t(std::min(a, b)) << 32) | std::max(a, b)] = 1;
            }
        }
        // A fold (the surface turning back on itself at zero thickness: a fin edge, a vertex
        // where faces of opposite normals meet) cancels its pseudo-normal to a numerically
        // arbitrary direction, which then decides inside-ness wrongly far from the surface
        // (an AutoMate socket, automate_isaacgymenvs/01036 Part_0, had a vertex whose angle-
        // weighted normals summed to 1.6e-5 of their weights: points 0.87 outside read as
        // inside). Such features go to the winding number too.
        constexpr double kFold = 1e-3;
        for (size_t i = 0; i < g->v.size(); ++i)
            if (g->vertex_normal[i].norm() < kFold * angle_sum[i]) g->vertex_reliable[i] = 0;
        // Where two sheets touch at a vertex (two fans round it), the sum of their normals is
        // not a pseudo-normal of either: the winding number decides there too.
        const std::vector<char> pinched = pinched_vertices(*g, fans);
        for (size_t i = 0; i < g->v.size(); ++i)
            if (pinched[i]) g->vertex_reliable[i] = 0;
        g->edge_reliable.assign(3 * g->tri.size(), 1);
        for (size_t t = 0; t < g->tri.size(); ++t)
            for (int k = 0; k < 3; ++k) {
                const uint32_t a = g->tri[t][k], b = g->tri[t][(k + 1) % 3];
                if (edge_bad.count((uint64_t(std::min(a, b)) << 32) | std::max(a, b)) ||
                    g->edge_normal[3 * t + k].norm() < kFold * 2.0)
                    g->edge_reliable[3 * t + k] = 0;
            }
    }
    for (const auto& p : g->v) g->radius = std::max(g->radius, p.norm());
    g->bvh = build_bvh(mesh);
    if (!g->tri.empty()) {
        compute_moments(*g);
        compute_slabs(*g);
        if (g->closed && surface_crosses_itself(*g, fans, sliver)) g->closed = false;
        if (g->closed && !shells_agree_with_winding_number(*g, fans, sliver)) g->closed = false;
        grid_check_inside(*g);
        compute_deep_points(*g);
    }
    return g;
}

}  // namespace cadmate
