// Host entry points of the surface queries: Eigen in, Eigen out, the shared code of
// sweep/hd/hd_queries.hpp in between (the CUDA kernels run the same code).
#include "sweep/surface_queries.hpp"

#include <cmath>

#include "sweep/hd/hd_queries.hpp"

namespace cadmate {
namespace {

ClosestHit from_hit(const hd::Hit& h) {
    ClosestHit out;
    out.dist = h.dist;
    out.tri = h.tri;
    out.point = from_hd(h.point);
    out.feature = h.feature;
    return out;
}

hd::Hit to_hit(const ClosestHit& h) {
    hd::Hit out;
    out.dist = h.dist;
    out.tri = h.tri;
    out.point = to_hd(h.point);
    out.feature = h.feature;
    return out;
}

}  // namespace

double point_triangle_distance(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c, Vec3* closest, int* feature) {
    hd::V3 q;
    const double d = hd::point_triangle_distance(to_hd(p), to_hd(a), to_hd(b), to_hd(c), &q, feature);
    if (closest) *closest = from_hd(q);
    return d;
}

ClosestHit closest_point(const PartGeometry& g, const Vec3& x, double max_dist) {
    return from_hit(hd::closest_point(view(g), to_hd(x), max_dist));
}

void triangles_within(const PartGeometry& g, const Vec3& x, double r, std::vector<uint32_t>& out) {
    const hd::GeomView gv = view(g);
    const double r2 = r * r;
    const hd::V3 p = to_hd(x);
    hd::visit_bvh(
        gv, [&](uint32_t, const BvhNode& n) { return hd::box_distance_sq(n, p) <= r2; },
        [&](uint32_t t) {
            if (hd::point_triangle_distance(p, hd::vert(gv, t, 0), hd::vert(gv, t, 1), hd::vert(gv, t, 2)) <= r)
                out.push_back(t);
            return true;
        });
}

bool triangles_touching(const PartGeometry& g, const Vec3& a, const Vec3& b, const Vec3& c, double tau,
                        std::vector<uint32_t>& out, size_t max_count) {
    std::vector<uint32_t> buf(max_count);
    uint32_t count = 0;
    const bool ok = hd::triangles_touching(view(g), to_hd(a), to_hd(b), to_hd(c), tau, buf.data(), &count,
                                           uint32_t(std::min<size_t>(max_count, UINT32_MAX)));
    out.insert(out.end(), buf.begin(), buf.begin() + count);
    return ok;
}

double surface_distance_to_triangle(const PartGeometry& g, const Vec3& a, const Vec3& b, const Vec3& c, double cap,
                                    double tau) {
    return hd::surface_distance_to_triangle(view(g), to_hd(a), to_hd(b), to_hd(c), cap, tau);
}

double winding_number_exact(const PartGeometry& g, const Vec3& x) {
    const hd::GeomView gv = view(g);
    const hd::V3 p = to_hd(x);
    double w = 0;
    for (uint32_t t = 0; t < gv.num_tri; ++t)
        w += hd::solid_angle(hd::vert(gv, t, 0) - p, hd::vert(gv, t, 1) - p, hd::vert(gv, t, 2) - p);
    return w / (4.0 * hd::kPi);
}

double winding_number(const PartGeometry& g, const Vec3& x, double beta) {
    return hd::winding_number(view(g), to_hd(x), beta);
}

bool inside_given_closest(const PartGeometry& g, const Vec3& x, const ClosestHit& hit) {
    return hd::inside_given_closest(view(g), to_hd(x), to_hit(hit));
}

bool inside(const PartGeometry& g, const Vec3& x) { return hd::inside(view(g), to_hd(x)); }

double depth_inside(const PartGeometry& g, const Vec3& x) {
    const hd::GeomView gv = view(g);
    const hd::V3 p = to_hd(x);
    const hd::Hit hit = hd::closest_point(gv, p);
    return hd::inside_given_closest(gv, p, hit) ? hit.dist : 0.0;
}

}  // namespace cadmate
