#include "core/pose.hpp"

#include <cmath>

namespace cadmate {

Mat3 euler_xyz_matrix(double rx, double ry, double rz) {
    const Mat3 Rx = Eigen::AngleAxisd(rx, Vec3::UnitX()).toRotationMatrix();
    const Mat3 Ry = Eigen::AngleAxisd(ry, Vec3::UnitY()).toRotationMatrix();
    const Mat3 Rz = Eigen::AngleAxisd(rz, Vec3::UnitZ()).toRotationMatrix();
    return Rz * Ry * Rx;
}

RigidTransform pose_transform(const Pose& p) {
    RigidTransform T;
    T.R = euler_xyz_matrix(p[3], p[4], p[5]);
    T.t = Vec3(p[0], p[1], p[2]);
    return T;
}

Pose add(const Pose& p, const Action& a) {
    Pose out;
    for (int i = 0; i < 6; ++i) out[i] = p[i] + a[i];
    return out;
}

Pose lerp_action(const Pose& p, const Action& a, double s) {
    Pose out;
    for (int i = 0; i < 6; ++i) out[i] = p[i] + s * a[i];
    return out;
}

double wrap_angle(double a) {
    if (!std::isfinite(a)) return a;
    // remainder() gives [-pi, pi]; map -pi to +pi so the interval is (-pi, pi].
    double w = std::remainder(a, 2.0 * M_PI);
    if (w <= -M_PI) w += 2.0 * M_PI;
    return w;
}

double translation_distance(const Pose& a, const Pose& b) {
    const double dx = a[0] - b[0], dy = a[1] - b[1], dz = a[2] - b[2];
    return std::sqrt(dx * dx + dy * dy + dz * dz);
}

double euler_wrapped_distance(const Pose& a, const Pose& b) {
    double s = 0.0;
    for (int i = 3; i < 6; ++i) {
        const double d = wrap_angle(a[i] - b[i]);
        s += d * d;
    }
    return std::sqrt(s);
}

double geodesic_angle(const Pose& a, const Pose& b) {
    const Mat3 Ra = euler_xyz_matrix(a[3], a[4], a[5]);
    const Mat3 Rb = euler_xyz_matrix(b[3], b[4], b[5]);
    // angle = atan2(|axis * sin|, cos) from the relative rotation; stabler than acos.
    const Mat3 Rrel = Ra.transpose() * Rb;
    const double c = (Rrel.trace() - 1.0) * 0.5;
    const Vec3 w(Rrel(2, 1) - Rrel(1, 2), Rrel(0, 2) - Rrel(2, 0), Rrel(1, 0) - Rrel(0, 1));
    const double sn = 0.5 * w.norm();
    return std::atan2(sn, c);
}

bool all_finite(const Pose& p) {
    for (double v : p)
        if (!std::isfinite(v)) return false;
    return true;
}

}  // namespace cadmate
