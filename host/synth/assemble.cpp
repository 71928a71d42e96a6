#include "synth/assemble.hpp"

#include <cmath>
#include <stdexcept>

namespace cadmate::synth {

namespace {
constexpr double kGrid = 0x1.0p19;  // snapping: world coordinates are multiples of 1/kGrid
double snap(double x) { return std::nearbyint(x * kGrid) / kGrid; }
}  // namespace

size_t plan_triangles(const Plan& plan, const std::vector<int>& segments) {
    size_t n = 0;
    for (size_t i = 0; i < plan.parts.size(); ++i)
        n += build_part(plan.parts[i].spec, tess_for(segments[i])).solid.t.size();
    return n;
}

WorldAssembly assemble(const Plan& plan, const std::vector<int>& segments, const Mat3& Rw) {
    const size_t N = plan.parts.size();
    std::vector<BuiltPart> built(N);
    Aabb box;
    for (size_t i = 0; i < N; ++i) {
        const PlannedPart& pp = plan.parts[i];
        built[i] = build_part(pp.spec, tess_for(segments[i]));
        for (auto& x : built[i].solid.v) {
            x = Rw * (pp.R * x + pp.T);
            box.extend(x);
        }
    }
    const Vec3 c = box.centre();
    const double side = box.size().maxCoeff();
    if (!(side > 0)) throw std::logic_error("synth: empty assembly");
    const double k = 10.0 / side;

    WorldAssembly out;
    out.scale = k;
    out.parts.resize(N);
    Aabb snapped;
    std::vector<Aabb> part_box(N);
    for (size_t i = 0; i < N; ++i) {
        for (auto& x : built[i].solid.v) {
            x = Vec3(snap((x.x() - c.x()) * k), snap((x.y() - c.y()) * k), snap((x.z() - c.z()) * k));
            part_box[i].extend(x);
        }
        snapped.extend(part_box[i]);
    }
    // Both are multiples of 2^-20, so these subtractions are exact.
    const Vec3 shift = snapped.centre();
    for (size_t i = 0; i < N; ++i) {
        const PlannedPart& pp = plan.parts[i];
        WorldPart& w = out.parts[i];
        const Vec3 pc = part_box[i].centre();
        w.centre = pc - shift;
        w.mesh.vertices.reserve(built[i].solid.v.size());
        for (const auto& x : built[i].solid.v) w.mesh.vertices.push_back((x - pc).cast<float>());
        w.mesh.triangles = std::move(built[i].solid.t);
        w.v = pp.v.isZero() ? Vec3::Zero() : Vec3((Rw * pp.v).normalized());
        w.tess = tess_for(segments[i]);
        w.segments = segments[i];
        for (const auto& h : built[i].holes) {
            WorldHole wh;
            wh.start = (Rw * (pp.R * h.start + pp.T) - c) * k - shift;
            wh.axis = Rw * pp.R * h.axis;
            wh.u = Rw * pp.R * h.u;
            wh.r = h.r * k;
            wh.n = h.n;
            wh.length = h.length * k;
            w.holes.push_back(wh);
        }
    }
    return out;
}

}  // namespace cadmate::synth
