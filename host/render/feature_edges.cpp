// Welding, edge classification and crease normals (see the header). Everything is sorted
// or indexed by input order, so the output is the same on every run.
#include "render/feature_edges.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <unordered_map>

namespace cadmate {
namespace {

struct KeyHash {
    size_t operator()(const std::array<uint32_t, 3>& k) const {
        uint64_t h = 0x9E3779B97F4A7C15ull;
        for (uint32_t x : k) h = (h ^ x) * 0xBF58476D1CE4E5B9ull;
        return size_t(h ^ (h >> 29));
    }
};

uint32_t bits(float f) {
    if (f == 0.0f) f = 0.0f;  // -0 and +0 are one position
    uint32_t u;
    std::memcpy(&u, &f, 4);
    return u;
}

}  // namespace

WeldedMesh weld(const Mesh& m) {
    WeldedMesh w;
    std::vector<uint32_t> remap(m.vertices.size(), 0);
    std::unordered_map<std::array<uint32_t, 3>, uint32_t, KeyHash> ids;
    ids.reserve(m.vertices.size());
    for (size_t i = 0; i < m.vertices.size(); ++i) {
        const auto& p = m.vertices[i];
        const std::array<uint32_t, 3> key = {bits(p.x()), bits(p.y()), bits(p.z())};
        auto [it, fresh] = ids.try_emplace(key, uint32_t(w.v.size()));
        if (fresh) w.v.push_back(p);
        remap[i] = it->second;
    }
    w.tri.reserve(m.triangles.size());
    w.face_normal.reserve(m.triangles.size());
    for (const auto& t : m.triangles) {
        std::array<uint32_t, 3> r{};
        bool ok = true;
        for (int k = 0; k < 3; ++k) {
            ok = ok && t[k] < remap.size();
            r[k] = ok ? remap[t[k]] : 0;
        }
        w.tri.push_back(r);
        Eigen::Vector3f n = Eigen::Vector3f::Zero();
        if (ok) {
            const Eigen::Vector3d a = w.v[r[0]].cast<double>(), b = w.v[r[1]].cast<double>(), c = w.v[r[2]].cast<double>();
            const Eigen::Vector3d nd = (b - a).cross(c - a);
            if (nd.norm() > 1e-14) n = nd.normalized().cast<float>();
        }
        w.face_normal.push_back(n);
    }
    return w;
}

EdgeSets classify_edges(const WeldedMesh& w, double angle_deg) {
    // (min, max, face, forward) per triangle edge, sorted so each edge's faces are adjacent.
    struct HalfEdge {
        uint32_t lo, hi, face;
        bool forward;  // walked lo -> hi
    };
    std::vector<HalfEdge> he;
    he.reserve(w.tri.size() * 3);
    for (uint32_t f = 0; f < w.tri.size(); ++f)
        for (int k = 0; k < 3; ++k) {
            const uint32_t a = w.tri[f][k], b = w.tri[f][(k + 1) % 3];
            if (a == b) continue;  // collapsed edge of a degenerate triangle
            he.push_back({std::min(a, b), std::max(a, b), f, a < b});
        }
    std::sort(he.begin(), he.end(), [](const HalfEdge& x, const HalfEdge& y) {
        return x.lo != y.lo ? x.lo < y.lo : x.hi != y.hi ? x.hi < y.hi : x.face < y.face;
    });
    const float cos_limit = float(std::cos(angle_deg * M_PI / 180.0));
    EdgeSets out;
    for (size_t i = 0; i < he.size();) {
        size_t j = i;
        while (j < he.size() && he[j].lo == he[i].lo && he[j].hi == he[i].hi) ++j;
        const size_t n = j - i;
        const std::array<uint32_t, 2> edge = {he[i].lo, he[i].hi};
        if (n != 2) {
            out.feature.push_back(edge);  // open boundary or non-manifold: always drawn
        } else {
            const Eigen::Vector3f& n0 = w.face_normal[he[i].face];
            Eigen::Vector3f n1 = w.face_normal[he[i + 1].face];
            // Consistently oriented neighbours walk the edge in opposite directions; a
            // misoriented one has an inverted normal that would fake a 180-degree crease.
            const bool flip = he[i].forward == he[i + 1].forward;
            if (flip) n1 = -n1;
            if (n0.squaredNorm() > 0 && n1.squaredNorm() > 0) {
                if (n0.dot(n1) < cos_limit)
                    out.feature.push_back(edge);
                else
                    out.smooth.push_back({edge[0], edge[1], he[i].face, he[i + 1].face, flip});
            }
        }
        i = j;
    }
    return out;
}

std::vector<Eigen::Vector3f> crease_normals(const WeldedMesh& w, double angle_deg) {
    // Faces around each vertex (CSR).
    std::vector<uint32_t> start(w.v.size() + 1, 0);
    for (const auto& t : w.tri)
        for (uint32_t v : t) ++start[v + 1];
    for (size_t i = 1; i < start.size(); ++i) start[i] += start[i - 1];
    std::vector<uint32_t> faces(start.back());
    std::vector<uint32_t> fill(start.begin(), start.end() - 1);
    for (uint32_t f = 0; f < w.tri.size(); ++f)
        for (uint32_t v : w.tri[f]) faces[fill[v]++] = f;

    // Area weights: |cross| of each face (double, for thin triangles).
    std::vector<float> area(w.tri.size());
    for (size_t f = 0; f < w.tri.size(); ++f) {
        const auto& t = w.tri[f];
        area[f] = float((w.v[t[1]] - w.v[t[0]]).cast<double>().cross((w.v[t[2]] - w.v[t[0]]).cast<double>()).norm());
    }
    const float cos_limit = float(std::cos(angle_deg * M_PI / 180.0));
    std::vector<Eigen::Vector3f> out(w.tri.size() * 3, Eigen::Vector3f::Zero());
    for (uint32_t f = 0; f < w.tri.size(); ++f) {
        const Eigen::Vector3f& nf = w.face_normal[f];
        for (int k = 0; k < 3; ++k) {
            const uint32_t v = w.tri[f][k];
            Eigen::Vector3f sum = Eigen::Vector3f::Zero();
            if (nf.squaredNorm() > 0)
                for (uint32_t i = start[v]; i < start[v + 1]; ++i) {
                    const uint32_t g = faces[i];
                    if (w.face_normal[g].dot(nf) >= cos_limit) sum += area[g] * w.face_normal[g];
                }
            out[size_t(f) * 3 + k] = sum.squaredNorm() > 0 ? Eigen::Vector3f(sum.normalized()) : nf;
        }
    }
    return out;
}

}  // namespace cadmate
