// Area-weighted surface sampling; see surface_sampling.hpp for the scheme and why it is
// independent of threads and poses.
#include "metrics/surface_sampling.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "core/rng.hpp"

namespace cadmate {

uint64_t fnv1a64(std::string_view bytes, uint64_t h) {
    for (unsigned char c : bytes) {
        h ^= c;
        h *= 0x100000001b3ull;
    }
    return h;
}

uint64_t sample_key(std::string_view assembly_id, std::string_view part_id, uint64_t seed) {
    uint64_t h = fnv1a64(assembly_id);
    h = fnv1a64(std::string_view("\0", 1), h);
    h = fnv1a64(part_id, h);
    return mix64(h ^ mix64(seed));
}

std::vector<Vec3> sample_surface(const Mesh& mesh, size_t n, uint64_t key) {
    const size_t t = mesh.triangles.size();
    if (t == 0) throw std::invalid_argument("surface sampling: the mesh has no triangles");
    std::vector<double> cumulative(t);
    double total = 0.0;
    for (size_t i = 0; i < t; ++i) {
        for (uint32_t v : mesh.triangles[i])
            if (v >= mesh.vertices.size())
                throw std::invalid_argument("surface sampling: triangle " + std::to_string(i) +
                                            " has vertex index " + std::to_string(v) + " out of range");
        const Vec3 a = mesh.vertices[mesh.triangles[i][0]].cast<double>();
        const Vec3 b = mesh.vertices[mesh.triangles[i][1]].cast<double>();
        const Vec3 c = mesh.vertices[mesh.triangles[i][2]].cast<double>();
        total += 0.5 * (b - a).cross(c - a).norm();
        cumulative[i] = total;
    }

    Rng rng(key);
    std::vector<Vec3> out;
    out.reserve(n);
    for (size_t k = 0; k < n; ++k) {
        size_t tri;
        const double u0 = rng.unit();
        if (total > 0.0) {
            // First triangle whose cumulative area exceeds u0 * total: zero-area triangles
            // (equal consecutive sums) are never chosen. Clamp for u0 * total rounding up.
            tri = size_t(std::upper_bound(cumulative.begin(), cumulative.end(), u0 * total) - cumulative.begin());
            tri = std::min(tri, t - 1);
        } else {
            tri = std::min(size_t(u0 * double(t)), t - 1);
        }
        const double r1 = std::sqrt(rng.unit());
        const double r2 = rng.unit();
        const Vec3 a = mesh.vertices[mesh.triangles[tri][0]].cast<double>();
        const Vec3 b = mesh.vertices[mesh.triangles[tri][1]].cast<double>();
        const Vec3 c = mesh.vertices[mesh.triangles[tri][2]].cast<double>();
        out.push_back((1.0 - r1) * a + (r1 * (1.0 - r2)) * b + (r1 * r2) * c);
    }
    return out;
}

void place_points(const std::vector<Vec3>& local, const Pose& pose, const Vec3& centre, double side, Cloud& out) {
    const RigidTransform tf = pose_transform(pose);
    out.reserve(out.size() + local.size());
    for (const Vec3& x : local) out.push_back(((tf.apply(x) - centre) / side).cast<float>());
}

}  // namespace cadmate
