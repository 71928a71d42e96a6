#include "synth/placement.hpp"

#include <cmath>
#include <stdexcept>

namespace cadmate::synth {

namespace {

// A part at a fixed pose, for the A.2 test: projections use the local vertices against
// the direction turned into the part's frame, so moving a candidate costs nothing.
struct Shape {
    const std::vector<Vec3>* local = nullptr;
    Mat3 R = Mat3::Identity();
    Vec3 t = Vec3::Zero();
    Aabb box;  // world

    Shape(const std::vector<Vec3>& pts, const Mat3& rot, const Vec3& at) : local(&pts), R(rot), t(at) {
        for (const auto& x : pts) box.extend(R * x + t);
    }
    Shape moved(const Vec3& at) const {
        Shape s = *this;
        s.box.lo += at - t;
        s.box.hi += at - t;
        s.t = at;
        return s;
    }
    void extent(const Vec3& d, double& lo, double& hi) const {
        const Vec3 dl = R.transpose() * d;
        double a = 1e300, b = -1e300;
        for (const auto& x : *local) {
            const double s = x.dot(dl);
            a = std::min(a, s);
            b = std::max(b, s);
        }
        const double off = t.dot(d);
        lo = std::min(lo, a + off);
        hi = std::max(hi, b + off);
    }
};

// A.2: A and B do not overlap iff |cA - cB| > alpha (L_A(d) + L_B(d)), d = (cA - cB)/|.|,
// centres = bounding-box centres of the vertex sets, L = extent of the projections on d.
// A relative hair of slack keeps the verdict stable under rounding when re-checked.
bool separated(const Shape& a, const std::vector<const Shape*>& b, double alpha) {
    Aabb bb;
    for (const auto* m : b) bb.extend(m->box);
    const Vec3 diff = a.box.centre() - bb.centre();
    const double dist = diff.norm();
    if (!(dist > 0)) return false;
    const Vec3 d = diff / dist;
    double alo = 1e300, ahi = -1e300, blo = 1e300, bhi = -1e300;
    a.extent(d, alo, ahi);
    for (const auto* m : b) m->extent(d, blo, bhi);
    return dist > alpha * ((ahi - alo) + (bhi - blo)) * (1 + 1e-9) + 1e-12;
}

bool overlaps_g(const Shape& a, const std::vector<Shape>& g, double alpha) {
    std::vector<const Shape*> all;
    for (const auto& m : g) all.push_back(&m);
    if (!separated(a, all, alpha)) return true;
    for (const auto& m : g)
        if (!separated(a, {&m}, alpha)) return true;
    return false;
}

Pose pose_of(const Vec3& t, double rx = 0, double ry = 0, double rz = 0) { return {t.x(), t.y(), t.z(), rx, ry, rz}; }

}  // namespace

std::vector<PartPlacement> place_parts(const std::vector<WorldPart>& parts, int base, const std::vector<int>& order,
                                       Rng& rng, const PlacementOptions& opt) {
    const size_t N = parts.size();
    std::vector<std::vector<Vec3>> local(N);
    std::vector<double> radius(N, 0.0);
    for (size_t i = 0; i < N; ++i)
        for (const auto& v : parts[i].mesh.vertices) {
            local[i].push_back(v.cast<double>());
            radius[i] = std::max(radius[i], local[i].back().norm());
        }
    std::vector<PartPlacement> out(N);
    for (size_t i = 0; i < N; ++i) out[i].final = out[i].initial = out[i].pre_insertion = pose_of(parts[i].centre);

    std::vector<Shape> g = {Shape(local[size_t(base)], Mat3::Identity(), parts[size_t(base)].centre)};
    std::vector<int> placed = {base};  // at final poses
    for (const int ai : order) {
        const size_t a = size_t(ai);
        const Vec3 v = parts[a].v;
        const Vec3 tf = parts[a].centre;
        // Random draws first, always the same count.
        const double phi = rng.uniform(0.0, 2.0 * M_PI);
        const double mag = rng.uniform(opt.offset_min, opt.offset_max);
        const bool rotate = rng.chance(opt.rotation_share);
        double ang[3];
        for (double& x : ang) x = rng.uniform(-opt.rotation_max, opt.rotation_max);
        if (!rotate) ang[0] = ang[1] = ang[2] = 0.0;

        // 1. A.2 steps along v.
        const Shape upright(local[a], Mat3::Identity(), tf);
        int k = 0;
        while (k < opt.max_iter && overlaps_g(upright.moved(tf + (k * opt.lambda) * v), g, opt.alpha)) ++k;
        // 2. Bounding sphere beyond the placed set along v.
        double h = -1e300;
        for (const int pi : placed)
            for (const auto& x : local[size_t(pi)]) h = std::max(h, (x + parts[size_t(pi)].centre).dot(v));
        const double need = h + opt.margin + radius[a] - tf.dot(v);
        const double s = std::max(k * opt.lambda, need + 1e-9 * (1.0 + std::abs(need)));
        const Vec3 pre = tf + s * v;
        // 3. Sideways offset (perpendicular to v), optional rotation, re-checked against G_t.
        const int ax = std::abs(v.x()) <= std::abs(v.y()) && std::abs(v.x()) <= std::abs(v.z()) ? 0
                       : std::abs(v.y()) <= std::abs(v.z())                                    ? 1
                                                                                              : 2;
        const Vec3 e1 = v.cross(Vec3::Unit(ax)).normalized(), e2 = v.cross(e1);
        const Vec3 t0 = pre + mag * (std::cos(phi) * e1 + std::sin(phi) * e2);
        const Mat3 R = euler_xyz_matrix(ang[0], ang[1], ang[2]);
        const Shape turned(local[a], R, t0);
        int k2 = 0;
        while (k2 < opt.fixup_iter && overlaps_g(turned.moved(t0 + (k2 * opt.lambda) * v), g, opt.alpha)) ++k2;
        const Vec3 ti = t0 + (k2 * opt.lambda) * v;

        PartPlacement& P = out[a];
        P.initial = pose_of(ti, ang[0], ang[1], ang[2]);
        P.pre_insertion = pose_of(pre);
        Action approach, insertion;
        for (int c = 0; c < 6; ++c) approach[size_t(c)] = P.pre_insertion[size_t(c)] - P.initial[size_t(c)];
        const Pose mid = add(P.initial, approach);
        for (int c = 0; c < 6; ++c) insertion[size_t(c)] = P.final[size_t(c)] - mid[size_t(c)];
        const Pose end = add(mid, insertion);
        for (int c = 0; c < 6; ++c)
            if (!(std::abs(end[size_t(c)] - P.final[size_t(c)]) <= 1e-12))
                throw std::logic_error("synth: trajectory does not end at the final pose");
        P.trajectory = {approach, insertion};
        g.push_back(turned.moved(ti));
        placed.push_back(ai);
    }
    return out;
}

}  // namespace cadmate::synth
