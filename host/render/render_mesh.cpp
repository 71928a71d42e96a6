// Builds the drawing arrays of a part mesh (see the header).
#include "render/render_mesh.hpp"

namespace cadmate {

std::shared_ptr<const RenderMesh> build_render_mesh(const Mesh& m, double feature_angle_deg) {
    auto r = std::make_shared<RenderMesh>();
    r->welded = weld(m);
    const WeldedMesh& w = r->welded;
    const std::vector<Eigen::Vector3f> n = crease_normals(w, feature_angle_deg);
    r->positions.reserve(w.tri.size() * 9);
    r->normals.reserve(w.tri.size() * 9);
    for (size_t f = 0; f < w.tri.size(); ++f)
        for (int k = 0; k < 3; ++k) {
            const Eigen::Vector3f& p = w.v[w.tri[f][k]];
            const Eigen::Vector3f& q = n[f * 3 + k];
            r->positions.insert(r->positions.end(), {p.x(), p.y(), p.z()});
            r->normals.insert(r->normals.end(), {q.x(), q.y(), q.z()});
        }
    EdgeSets e = classify_edges(w, feature_angle_deg);
    r->feature_lines.reserve(e.feature.size() * 6);
    for (const auto& [a, b] : e.feature) {
        const Eigen::Vector3f& p = w.v[a];
        const Eigen::Vector3f& q = w.v[b];
        r->feature_lines.insert(r->feature_lines.end(), {p.x(), p.y(), p.z(), q.x(), q.y(), q.z()});
    }
    r->smooth = std::move(e.smooth);
    for (const auto& v : w.v) {
        r->box.extend(v.cast<double>());
        r->radius = std::max(r->radius, double(v.cast<double>().norm()));
    }
    return r;
}

void append_silhouettes(const RenderMesh& m, const Vec3& eye_local, std::vector<float>& out) {
    const Eigen::Vector3f eye = eye_local.cast<float>();
    const WeldedMesh& w = m.welded;
    for (const SmoothEdge& e : m.smooth) {
        const Eigen::Vector3f& p = w.v[e.a];
        const Eigen::Vector3f to_eye = eye - p;
        const float s0 = w.face_normal[e.f0].dot(to_eye);
        float s1 = w.face_normal[e.f1].dot(to_eye);
        if (e.flip1) s1 = -s1;
        if ((s0 > 0) != (s1 > 0)) {
            const Eigen::Vector3f& q = w.v[e.b];
            out.insert(out.end(), {p.x(), p.y(), p.z(), q.x(), q.y(), q.z()});
        }
    }
}

}  // namespace cadmate
