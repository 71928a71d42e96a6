// Look-at and perspective matrices written out (no GLU), so tests can compare them with a
// hand-computed projection.
#include "render/camera.hpp"

#include <cmath>

namespace cadmate {
namespace {

struct Basis {
    Vec3 right, up, forward;
};

Basis basis(const Camera& c) {
    Basis b;
    b.forward = (c.target - c.eye).normalized();
    Vec3 r = b.forward.cross(c.up);
    // Looking straight along `up`: any right vector orthogonal to forward will do.
    if (r.squaredNorm() < 1e-24) r = b.forward.cross(std::abs(b.forward.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY());
    b.right = r.normalized();
    b.up = b.right.cross(b.forward);
    return b;
}

double focal(const Camera& c) { return 1.0 / std::tan(0.5 * c.fov_deg * M_PI / 180.0); }

}  // namespace

Mat4 Camera::view_matrix() const {
    const Basis b = basis(*this);
    Mat4 m = Mat4::Identity();
    m.block<1, 3>(0, 0) = b.right.transpose();
    m.block<1, 3>(1, 0) = b.up.transpose();
    m.block<1, 3>(2, 0) = -b.forward.transpose();
    m(0, 3) = -b.right.dot(eye);
    m(1, 3) = -b.up.dot(eye);
    m(2, 3) = b.forward.dot(eye);
    return m;
}

Mat4 Camera::projection_matrix(int width, int height, double n, double f) const {
    // The field of view spans the larger side; the other side gets proportionally less.
    const double k = focal(*this);
    const double sx = width >= height ? k : k * double(height) / double(width);
    const double sy = height >= width ? k : k * double(width) / double(height);
    Mat4 p = Mat4::Zero();
    p(0, 0) = sx;
    p(1, 1) = sy;
    p(2, 2) = -(f + n) / (f - n);
    p(2, 3) = -2.0 * f * n / (f - n);
    p(3, 2) = -1.0;
    return p;
}

double Camera::view_depth(const Vec3& p) const { return (p - eye).dot((target - eye).normalized()); }

Projected project(const Camera& c, const Vec3& p, int width, int height) {
    const Basis b = basis(c);
    const Vec3 d = p - c.eye;
    Projected out;
    out.depth = d.dot(b.forward);
    out.in_front = out.depth > 0;
    if (!out.in_front) return out;
    const double k = focal(c);
    const double half = 0.5 * double(std::max(width, height));
    out.x = 0.5 * width + k * half * d.dot(b.right) / out.depth;
    out.y = 0.5 * height - k * half * d.dot(b.up) / out.depth;
    return out;
}

Camera orbit_camera(double az, double radius, double height) {
    Camera c;
    c.eye = Vec3(radius * std::cos(az), radius * std::sin(az), height);
    c.target = Vec3::Zero();
    c.up = Vec3::UnitZ();
    c.fov_deg = kStandardFovDeg;
    return c;
}

Camera standard_camera(int i) { return orbit_camera(kStandardAzimuthsDeg.at(size_t(i)) * M_PI / 180.0); }

Camera fit_camera(const Camera& c, const Vec3& centre, double radius, double margin) {
    const Vec3 dir = (c.eye - c.target).normalized();
    const double half = 0.5 * c.fov_deg * M_PI / 180.0 * (1.0 - margin);
    // A sphere of radius r at distance d subtends asin(r / d): fits when d >= r / sin(half).
    const double d = std::max(radius, 1e-6) / std::sin(half);
    Camera out = c;
    out.target = centre;
    out.eye = centre + d * dir;
    return out;
}

}  // namespace cadmate
