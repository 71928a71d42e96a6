#include "synth/planar.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace cadmate::synth {

namespace {
constexpr double kTwoPi = 2.0 * M_PI;
constexpr double kAngleTol = 1e-11;
constexpr double kMinTwiceArea = 1e-14;
}  // namespace

V2 unit_circle_point(int k, int n, double phase) {
    if (phase == 0.0 && (4 * int64_t(k)) % n == 0) {
        switch (((4 * int64_t(k)) / n) % 4) {
            case 0: return V2(1, 0);
            case 1: return V2(0, 1);
            case 2: return V2(-1, 0);
            default: return V2(0, -1);
        }
    }
    const double a = phase + kTwoPi * double(k) / double(n);
    return V2(std::cos(a), std::sin(a));
}

double polygon_vertex_radius(double r, int n, bool circumscribed) {
    return circumscribed ? r / std::cos(M_PI / double(n)) : r;
}

double polygon_area(double r, int n, bool circumscribed) {
    const double R = polygon_vertex_radius(r, n, circumscribed);
    return 0.5 * double(n) * R * R * std::sin(kTwoPi / double(n));
}

double orient2d(const V2& a, const V2& b, const V2& c) {
    return (b.x() - a.x()) * (c.y() - a.y()) - (b.y() - a.y()) * (c.x() - a.x());
}

void check_ccw(const std::vector<V2>& pts, const std::vector<Tri>& tris, const char* what,
               double min_area) {
    for (const auto& t : tris)
        if (!(orient2d(pts[t[0]], pts[t[1]], pts[t[2]]) > min_area))
            throw std::logic_error(std::string("synth: non-positive face triangle in ") + what);
}

std::vector<Tri> triangulate_ring(const std::vector<V2>& pts, const std::vector<uint32_t>& outer,
                                  const std::vector<uint32_t>& inner, const V2& centre) {
    const size_t m = outer.size(), n = inner.size();
    if (m < 3 || n < 3) throw std::logic_error("synth: ring loops need 3+ vertices");
    auto angle = [&](const V2& p) { return std::atan2(p.y() - centre.y(), p.x() - centre.x()); };
    auto foot = [&](size_t i) {
        const V2 a = pts[outer[i]], b = pts[outer[(i + 1) % m]];
        const V2 ab = b - a;
        const double t = std::clamp((centre - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
        return V2(a + t * ab);
    };
    const double base = angle(foot(m - 1));
    // Angle relative to the sweep start, in [0, 2pi); a hair below 2pi counts as 0.
    auto rel = [&](double a) {
        double r = std::fmod(a - base, kTwoPi);
        if (r < 0) r += kTwoPi;
        if (r > kTwoPi - kAngleTol) r -= kTwoPi;
        return r;
    };
    std::vector<double> phi(m);
    for (size_t i = 0; i + 1 < m; ++i) {
        phi[i] = rel(angle(foot(i)));
        if (i > 0 && phi[i] < phi[i - 1] - 1e-9)
            throw std::logic_error("synth: outer loop not star-shaped about the ring centre");
    }
    phi[m - 1] = kTwoPi;
    size_t j0 = 0;
    for (size_t j = 1; j < n; ++j)
        if (rel(angle(pts[inner[j]])) < rel(angle(pts[inner[j0]]))) j0 = j;
    std::vector<double> psi(n + 1);
    for (size_t k = 0; k < n; ++k) psi[k] = rel(angle(pts[inner[(j0 + k) % n]]));
    psi[n] = psi[0] + kTwoPi;

    std::vector<Tri> out;
    out.reserve(m + n);
    size_t i = 0, k = 0;
    auto H = [&](size_t kk) { return inner[(j0 + kk) % n]; };
    while (i < m || k < n) {
        const bool can_outer = i < m, can_inner = k < n;
        bool take_inner = !can_outer || (can_inner && psi[k + 1] <= phi[i] + 1e-12);
        Tri to{}, ti{};
        double ao = -1, ai = -1;
        if (can_outer) {
            to = {outer[i], outer[(i + 1) % m], H(k)};
            ao = orient2d(pts[to[0]], pts[to[1]], pts[to[2]]);
        }
        if (can_inner) {
            ti = {outer[i % m], H(k + 1), H(k)};
            ai = orient2d(pts[ti[0]], pts[ti[1]], pts[ti[2]]);
        }
        // The sweep rule is the plan; positivity is the law (see header).
        if (take_inner && !(ai > kMinTwiceArea) && ao > kMinTwiceArea) take_inner = false;
        if (!take_inner && !(ao > kMinTwiceArea) && ai > kMinTwiceArea) take_inner = true;
        if (take_inner) {
            if (!(ai > kMinTwiceArea)) throw std::logic_error("synth: ring triangulation failed");
            out.push_back(ti);
            ++k;
        } else {
            if (!(ao > kMinTwiceArea)) throw std::logic_error("synth: ring triangulation failed");
            out.push_back(to);
            ++i;
        }
    }
    return out;
}

}  // namespace cadmate::synth
