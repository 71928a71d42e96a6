// A.1 view scoring. Visibility: a sample is seen when it projects inside the image and the
// segment from the eye to it is unoccluded up to a hair before the sample (Embree
// occlusion rays against every part at its pose, the sample's own part included, so the
// back of a part does not count as seen).
#include "render/reference_view.hpp"

#include <embree3/rtcore.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "core/embree_device.hpp"
#include "core/rng.hpp"

namespace cadmate {
namespace {

// World-space triangles of every part, one Embree geometry each.
class WorldScene {
public:
    WorldScene(const Assembly& a, const std::vector<Pose>& poses) {
        RTCDevice dev = embree_device();
        scene_ = rtcNewScene(dev);
        for (size_t i = 0; i < a.parts.size(); ++i) {
            const Mesh& m = *a.parts[i].mesh;
            if (m.triangles.empty() || m.vertices.empty()) continue;
            const RigidTransform T = pose_transform(poses[i]);
            RTCGeometry g = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_TRIANGLE);
            auto* v = static_cast<float*>(
                rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), m.vertices.size()));
            for (size_t k = 0; k < m.vertices.size(); ++k) {
                const Vec3 p = T.apply(m.vertices[k].cast<double>());
                v[3 * k] = float(p.x()), v[3 * k + 1] = float(p.y()), v[3 * k + 2] = float(p.z());
            }
            auto* idx = static_cast<unsigned*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                                       3 * sizeof(unsigned), m.triangles.size()));
            for (size_t k = 0; k < m.triangles.size(); ++k)
                for (int c = 0; c < 3; ++c) idx[3 * k + c] = std::min<unsigned>(m.triangles[k][c], unsigned(m.vertices.size() - 1));
            rtcCommitGeometry(g);
            rtcAttachGeometry(scene_, g);
            rtcReleaseGeometry(g);
        }
        rtcSetSceneBuildQuality(scene_, RTC_BUILD_QUALITY_HIGH);
        // Joined on this thread (not Embree's own arena), alone: the same tree on every run.
        embree_single_threaded([&] { rtcJoinCommitScene(scene_); });
    }
    ~WorldScene() { rtcReleaseScene(scene_); }
    WorldScene(const WorldScene&) = delete;
    WorldScene& operator=(const WorldScene&) = delete;

    // True when nothing lies on the segment from `from` to within `gap` of `to`.
    bool clear(const Vec3& from, const Vec3& to, double gap) const {
        const Vec3 d = to - from;
        const double len = d.norm();
        if (len <= gap) return true;
        RTCIntersectContext ctx;
        rtcInitIntersectContext(&ctx);
        RTCRay ray{};
        ray.org_x = float(from.x()), ray.org_y = float(from.y()), ray.org_z = float(from.z());
        ray.dir_x = float(d.x() / len), ray.dir_y = float(d.y() / len), ray.dir_z = float(d.z() / len);
        ray.tnear = 0.0f;
        ray.tfar = float(len - gap);
        ray.mask = 0xFFFFFFFFu;
        ray.time = 0.0f;
        rtcOccluded1(scene_, &ctx, &ray);
        return ray.tfar >= 0.0f;  // Embree sets tfar to -inf on a hit
    }

private:
    RTCScene scene_ = nullptr;
};

}  // namespace

std::vector<Vec3> surface_samples(const Mesh& m, int count, uint64_t seed) {
    std::vector<double> cdf;
    cdf.reserve(m.triangles.size());
    double total = 0;
    auto corner = [&](uint32_t i) { return i < m.vertices.size() ? m.vertices[i].cast<double>() : Vec3(Vec3::Zero()); };
    for (const auto& t : m.triangles) {
        total += 0.5 * (corner(t[1]) - corner(t[0])).cross(corner(t[2]) - corner(t[0])).norm();
        cdf.push_back(total);
    }
    std::vector<Vec3> out;
    if (!(total > 0) || count <= 0) return out;
    Rng rng(seed);
    out.reserve(size_t(count));
    for (int s = 0; s < count; ++s) {
        const double u = rng.unit() * total;
        const size_t k = std::min(size_t(std::upper_bound(cdf.begin(), cdf.end(), u) - cdf.begin()), cdf.size() - 1);
        double a = rng.unit(), b = rng.unit();
        if (a + b > 1) a = 1 - a, b = 1 - b;  // fold the square onto the triangle
        const auto& t = m.triangles[k];
        out.push_back(corner(t[0]) + a * (corner(t[1]) - corner(t[0])) + b * (corner(t[2]) - corner(t[0])));
    }
    return out;
}

ReferenceView choose_reference_view(const Assembly& a, const std::vector<Pose>& poses, const ReferenceViewOptions& opt) {
    if (poses.size() != a.parts.size()) throw std::runtime_error("reference view: one pose per part expected");
    for (const Part& p : a.parts)
        if (!p.mesh) throw std::runtime_error("reference view: part " + p.id + " has no mesh loaded");
    const WorldScene scene(a, poses);

    // World samples per part, and every vertex for the projected bounding box.
    std::vector<std::vector<Vec3>> samples(a.parts.size());
    std::vector<Vec3> vertices;
    for (size_t i = 0; i < a.parts.size(); ++i) {
        const RigidTransform T = pose_transform(poses[i]);
        for (const Vec3& p : surface_samples(*a.parts[i].mesh, opt.samples_per_part, mix64(opt.seed ^ (i + 1))))
            samples[i].push_back(T.apply(p));
        for (const auto& v : a.parts[i].mesh->vertices) vertices.push_back(T.apply(v.cast<double>()));
    }
    // A sample is "at" the first hit within this distance: float rays against float
    // triangles, in a scene about 10 units across.
    constexpr double kGap = 1e-3;
    constexpr int kRes = 1000;  // projection into [0,1]^2 through a nominal square image

    ReferenceView out;
    for (int hemi = 0; hemi < 2; ++hemi)
        for (int k = 0; k < opt.azimuth_steps; ++k) {
            ViewScore v;
            v.azimuth_rad = 2.0 * M_PI * k / opt.azimuth_steps;
            v.height = hemi == 0 ? opt.height : -opt.height;
            v.camera = orbit_camera(v.azimuth_rad, opt.radius, v.height);
            double rmin = 1e300, rsum = 0;
            int counted = 0;
            for (size_t i = 0; i < a.parts.size(); ++i) {
                if (samples[i].empty()) {
                    v.visible.push_back(-1);
                    continue;
                }
                size_t seen = 0;
                for (const Vec3& p : samples[i]) {
                    const Projected q = project(v.camera, p, kRes, kRes);
                    if (!q.in_front || q.x < 0 || q.x > kRes || q.y < 0 || q.y > kRes) continue;
                    seen += scene.clear(v.camera.eye, p, kGap);
                }
                const double r = double(seen) / double(samples[i].size());
                v.visible.push_back(r);
                rmin = std::min(rmin, r);
                rsum += r;
                ++counted;
            }
            v.s_vis = counted ? 0.7 * rmin + 0.3 * rsum / counted : 0.0;
            double x0 = 1, x1 = 0, y0 = 1, y1 = 0;
            for (const Vec3& p : vertices) {
                const Projected q = project(v.camera, p, kRes, kRes);
                if (!q.in_front) continue;
                const double x = std::clamp(q.x / kRes, 0.0, 1.0), y = std::clamp(q.y / kRes, 0.0, 1.0);
                x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
            }
            v.a_bbox = x1 > x0 && y1 > y0 ? (x1 - x0) * (y1 - y0) : 0.0;
            double dsum = 0;
            for (const Pose& p : poses) dsum += (Vec3(p[0], p[1], p[2]) - v.camera.eye).norm();
            v.d_avg = poses.empty() ? 0.0 : dsum / double(poses.size());
            v.s_area = v.a_bbox * std::sqrt(v.d_avg);
            v.score = 0.5 * v.s_vis + 0.5 * v.s_area;
            out.candidates.push_back(std::move(v));
        }
    for (size_t i = 1; i < out.candidates.size(); ++i)
        if (out.candidates[i].score > out.candidates[out.best].score) out.best = i;
    return out;
}

}  // namespace cadmate
