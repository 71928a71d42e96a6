#include "core/mesh.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <unordered_map>

namespace cadmate {

Aabb mesh_bounds(const Mesh& m) {
    Aabb b;
    for (const auto& v : m.vertices) b.extend(v.cast<double>());
    return b;
}

MeshTopology mesh_topology(const Mesh& m) {
    // Key an undirected edge by (min, max); count uses and how often each direction occurs.
    struct EdgeUse {
        uint32_t forward = 0;   // walked min -> max
        uint32_t backward = 0;  // walked max -> min
    };
    std::unordered_map<uint64_t, EdgeUse> edges;
    edges.reserve(m.triangles.size() * 3 / 2 + 1);
    for (const auto& t : m.triangles) {
        for (int k = 0; k < 3; ++k) {
            const uint32_t a = t[k], b = t[(k + 1) % 3];
            if (a == b) continue;
            const uint64_t key = (uint64_t(std::min(a, b)) << 32) | std::max(a, b);
            auto& e = edges[key];
            (a < b ? e.forward : e.backward)++;
        }
    }
    MeshTopology topo;
    for (const auto& [key, e] : edges) {
        const uint32_t uses = e.forward + e.backward;
        if (e.forward != e.backward)
            topo.unbalanced.push_back({uint32_t(key >> 32), uint32_t(key), int(e.forward) - int(e.backward)});
        if (uses == 1) ++topo.open_edges;
        else if (uses > 2) ++topo.nonmanifold_edges;
        else if (e.forward != 1) ++topo.misoriented_edges;
    }
    // The map's order is not the same from run to run; sums over the edges must be.
    std::sort(topo.unbalanced.begin(), topo.unbalanced.end(),
              [](const auto& x, const auto& y) { return x.a != y.a ? x.a < y.a : x.b < y.b; });
    return topo;
}

double mesh_signed_volume(const Mesh& m) {
    double v = 0.0;
    for (const auto& t : m.triangles) {
        const Eigen::Vector3d a = m.vertices[t[0]].cast<double>();
        const Eigen::Vector3d b = m.vertices[t[1]].cast<double>();
        const Eigen::Vector3d c = m.vertices[t[2]].cast<double>();
        v += a.dot(b.cross(c));
    }
    return v / 6.0;
}

double mesh_surface_area(const Mesh& m) {
    double s = 0.0;
    for (const auto& t : m.triangles) {
        const Eigen::Vector3d a = m.vertices[t[0]].cast<double>();
        const Eigen::Vector3d b = m.vertices[t[1]].cast<double>();
        const Eigen::Vector3d c = m.vertices[t[2]].cast<double>();
        s += 0.5 * (b - a).cross(c - a).norm();
    }
    return s;
}

}  // namespace cadmate
