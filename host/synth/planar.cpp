#include "synth/planar.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace cadmate::synth {

namespace {
constexpr double kTwoPi = 2.0 * M_PI;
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

namespace {

// Shape quality of a counter-clockwise triangle: twice its area over the sum of squared
// edge lengths (scale free, largest for an equilateral one); -1 when not strictly CCW.
double quality(const V2& a, const V2& b, const V2& c) {
    const double a2 = orient2d(a, b, c);
    if (!(a2 > kMinTwiceArea)) return -1.0;
    return a2 / ((b - a).squaredNorm() + (c - b).squaredNorm() + (a - c).squaredNorm());
}

// Best strip from (outer[0], inner[j0]) around both loops back to the same pair: a
// monotone path in the (i, k) grid, each step one triangle; maximises the worst
// triangle's quality. Empty when every path has a non-CCW triangle.
std::vector<Tri> best_strip(const std::vector<V2>& pts, const std::vector<uint32_t>& outer,
                            const std::vector<uint32_t>& inner, size_t j0) {
    const size_t m = outer.size(), n = inner.size(), W = n + 1;
    auto O = [&](size_t i) { return outer[i % m]; };
    auto H = [&](size_t k) { return inner[(j0 + k) % n]; };
    std::vector<double> best((m + 1) * W, -2.0);
    std::vector<char> from((m + 1) * W, 0);  // 1: outer step, 2: inner step
    best[0] = 1e300;
    for (size_t i = 0; i <= m; ++i)
        for (size_t k = 0; k <= n; ++k) {
            double& b = best[i * W + k];
            if (i > 0 && best[(i - 1) * W + k] > 0) {
                const double q = quality(pts[O(i - 1)], pts[O(i)], pts[H(k)]);
                const double v = std::min(best[(i - 1) * W + k], q);
                if (v > 0 && v > b) {
                    b = v;
                    from[i * W + k] = 1;
                }
            }
            if (k > 0 && best[i * W + k - 1] > 0) {
                const double q = quality(pts[O(i)], pts[H(k)], pts[H(k - 1)]);
                const double v = std::min(best[i * W + k - 1], q);
                if (v > 0 && v > b) {
                    b = v;
                    from[i * W + k] = 2;
                }
            }
        }
    std::vector<Tri> out;
    if (!(best[m * W + n] > 0)) return out;
    for (size_t i = m, k = n; i > 0 || k > 0;) {
        if (from[i * W + k] == 1) {
            out.push_back({O(i - 1), O(i), H(k)});
            --i;
        } else {
            out.push_back({O(i), H(k), H(k - 1)});
            --k;
        }
    }
    std::reverse(out.begin(), out.end());
    return out;
}

}  // namespace

std::vector<Tri> triangulate_ring(const std::vector<V2>& pts, const std::vector<uint32_t>& outer,
                                  const std::vector<uint32_t>& inner, const V2& centre) {
    const size_t m = outer.size(), n = inner.size();
    if (m < 3 || n < 3) throw std::logic_error("synth: ring loops need 3+ vertices");
    // Start pairing: the inner vertex angularly closest to outer[0] as seen from the centre.
    auto angle = [&](const V2& p) { return std::atan2(p.y() - centre.y(), p.x() - centre.x()); };
    const double a0 = angle(pts[outer[0]]);
    auto gap = [&](size_t j) {
        const double d = std::abs(std::remainder(angle(pts[inner[j]]) - a0, kTwoPi));
        return d;
    };
    std::vector<size_t> starts(n);
    for (size_t j = 0; j < n; ++j) starts[j] = j;
    std::stable_sort(starts.begin(), starts.end(), [&](size_t x, size_t y) { return gap(x) < gap(y); });
    for (size_t t = 0; t < std::min<size_t>(n, 8); ++t) {
        auto tris = best_strip(pts, outer, inner, starts[t]);
        if (!tris.empty()) return tris;
    }
    throw std::logic_error("synth: ring triangulation failed");
}

}  // namespace cadmate::synth
