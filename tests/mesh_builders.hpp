// Small closed, outward-oriented meshes for collision tests, in part-local coordinates with
// the origin at the bounding-box centre (SPEC 2). Cylinders and holes run along z.
#pragma once

#include <cmath>
#include <stdexcept>

#include "core/mesh.hpp"

namespace cadmate::test_meshes {

// How a circle of radius r is approximated by an n-gon: INSCRIBED puts the vertices on the
// circle (the polygon lies inside it), CIRCUMSCRIBED puts the edge midpoints on it (the
// polygon contains it). A tight fit is an inscribed peg in a circumscribed hole.
enum class Polygon { Inscribed, Circumscribed };

inline double vertex_radius(double r, int n, Polygon mode) {
    return mode == Polygon::Inscribed ? r : r / std::cos(M_PI / n);
}

namespace detail {

inline uint32_t add_vertex(Mesh& m, double x, double y, double z) {
    m.vertices.emplace_back(float(x), float(y), float(z));
    return uint32_t(m.vertices.size() - 1);
}
inline void quad(Mesh& m, uint32_t a, uint32_t b, uint32_t c, uint32_t d) {  // a b c d counter-clockwise
    m.triangles.push_back({a, b, c});
    m.triangles.push_back({a, c, d});
}
// Shift so the bounding-box centre is the origin (SPEC 2's part-local frame).
inline void recentre(Mesh& m) {
    const Eigen::Vector3f c = mesh_bounds(m).centre().cast<float>();
    for (auto& v : m.vertices) v -= c;
}

}  // namespace detail

// Axis-aligned box of size sx x sy x sz centred at the origin.
inline Mesh box(double sx, double sy, double sz) {
    Mesh m;
    for (int i = 0; i < 8; ++i)
        detail::add_vertex(m, (i & 1 ? 0.5 : -0.5) * sx, (i & 2 ? 0.5 : -0.5) * sy, (i & 4 ? 0.5 : -0.5) * sz);
    // Vertex i has x = bit 0, y = bit 1, z = bit 2; each face counter-clockwise seen from outside.
    detail::quad(m, 0, 2, 3, 1);  // z-
    detail::quad(m, 4, 5, 7, 6);  // z+
    detail::quad(m, 0, 1, 5, 4);  // y-
    detail::quad(m, 2, 6, 7, 3);  // y+
    detail::quad(m, 0, 4, 6, 2);  // x-
    detail::quad(m, 1, 3, 7, 5);  // x+
    return m;
}

inline Mesh cube(double side) { return box(side, side, side); }

// Cylinder of radius r and height h along z, n segments, vertex k at angle 2 pi k / n.
// For even n the axis passes through the origin.
inline Mesh cylinder(double r, double h, int n, Polygon mode) {
    if (n < 3) throw std::invalid_argument("cylinder: n < 3");
    Mesh m;
    const double rv = vertex_radius(r, n, mode);
    for (int k = 0; k < n; ++k) {
        const double a = 2 * M_PI * k / n;
        detail::add_vertex(m, rv * std::cos(a), rv * std::sin(a), -0.5 * h);  // 2k: bottom
        detail::add_vertex(m, rv * std::cos(a), rv * std::sin(a), 0.5 * h);   // 2k + 1: top
    }
    const uint32_t cb = detail::add_vertex(m, 0, 0, -0.5 * h), ct = detail::add_vertex(m, 0, 0, 0.5 * h);
    for (int k = 0; k < n; ++k) {
        const uint32_t b0 = 2 * k, t0 = 2 * k + 1, b1 = 2 * ((k + 1) % n), t1 = b1 + 1;
        detail::quad(m, b0, b1, t1, t0);
        m.triangles.push_back({cb, b1, b0});
        m.triangles.push_back({ct, t0, t1});
    }
    detail::recentre(m);
    return m;
}

// Tube: outer n-gon of radius R (inscribed), through-hole of radius r (circumscribed n-gon,
// so a peg of radius r fits), height h along z.
inline Mesh tube(double R, double r, double h, int n) {
    if (n < 3 || vertex_radius(r, n, Polygon::Circumscribed) >= R) throw std::invalid_argument("tube: bad sizes");
    Mesh m;
    const double ri = vertex_radius(r, n, Polygon::Circumscribed);
    for (int k = 0; k < n; ++k) {
        const double c = std::cos(2 * M_PI * k / n), s = std::sin(2 * M_PI * k / n);
        detail::add_vertex(m, R * c, R * s, -0.5 * h);    // 4k: outer bottom
        detail::add_vertex(m, R * c, R * s, 0.5 * h);     // 4k + 1: outer top
        detail::add_vertex(m, ri * c, ri * s, -0.5 * h);  // 4k + 2: inner bottom
        detail::add_vertex(m, ri * c, ri * s, 0.5 * h);   // 4k + 3: inner top
    }
    for (int k = 0; k < n; ++k) {
        const uint32_t o = 4 * k, p = 4 * ((k + 1) % n);
        detail::quad(m, o, p, p + 1, o + 1);          // outer wall, facing out
        detail::quad(m, o + 2, o + 3, p + 3, p + 2);  // hole wall, facing the axis
        detail::quad(m, o + 1, p + 1, p + 3, o + 3);  // top annulus
        detail::quad(m, o, o + 2, p + 2, p);          // bottom annulus
    }
    detail::recentre(m);
    return m;
}

// Square plate side x side x thickness t (t along z) with a through-hole of radius r along z
// at its centre, a circumscribed n-gon (n a multiple of 8, so the rays through the hole's
// vertices hit the plate's corners and every sector between two rays is convex).
inline Mesh plate_with_hole(double side, double t, double r, int n) {
    if (n < 8 || n % 8 != 0 || vertex_radius(r, n, Polygon::Circumscribed) >= 0.5 * side)
        throw std::invalid_argument("plate_with_hole: bad sizes");
    Mesh m;
    const double ri = vertex_radius(r, n, Polygon::Circumscribed);
    for (int k = 0; k < n; ++k) {
        const double c = std::cos(2 * M_PI * k / n), s = std::sin(2 * M_PI * k / n);
        const double to_square = 0.5 * side / std::max(std::abs(c), std::abs(s));  // ray to the plate's rim
        detail::add_vertex(m, to_square * c, to_square * s, -0.5 * t);  // 4k: rim bottom
        detail::add_vertex(m, to_square * c, to_square * s, 0.5 * t);   // 4k + 1: rim top
        detail::add_vertex(m, ri * c, ri * s, -0.5 * t);                // 4k + 2: hole bottom
        detail::add_vertex(m, ri * c, ri * s, 0.5 * t);                 // 4k + 3: hole top
    }
    for (int k = 0; k < n; ++k) {
        const uint32_t o = 4 * k, p = 4 * ((k + 1) % n);
        detail::quad(m, o, p, p + 1, o + 1);          // rim (rays from corner to corner stay on one side)
        detail::quad(m, o + 2, o + 3, p + 3, p + 2);  // hole wall
        detail::quad(m, o + 1, p + 1, p + 3, o + 3);  // top
        detail::quad(m, o, o + 2, p + 2, p);          // bottom
    }
    detail::recentre(m);
    return m;
}

// Cube of side `side` with a square window `window` x `window` cut out of the middle of its
// top (z+) face: an open surface (the window's four edges are its boundary), whose winding
// number's 0.5 level set spans the window (the window's plane itself: a planar boundary).
inline Mesh cube_with_window(double side, double window) {
    if (!(window > 0 && window < side)) throw std::invalid_argument("cube_with_window: bad sizes");
    Mesh m = box(side, side, side);
    m.triangles.erase(m.triangles.begin() + 2, m.triangles.begin() + 4);  // the z+ face
    for (int i = 0; i < 4; ++i)  // 8 + i: the window's corners, x = bit 0, y = bit 1
        detail::add_vertex(m, (i & 1 ? 0.5 : -0.5) * window, (i & 2 ? 0.5 : -0.5) * window, 0.5 * side);
    // The ring between the face's rim (4 5 7 6) and the window (8 9 11 10), counter-clockwise from above.
    detail::quad(m, 4, 5, 9, 8);
    detail::quad(m, 5, 7, 11, 9);
    detail::quad(m, 7, 6, 10, 11);
    detail::quad(m, 6, 4, 8, 10);
    return m;
}

}  // namespace cadmate::test_meshes
