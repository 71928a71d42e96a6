// Poses and actions of SPEC 1: [tx, ty, tz, rx, ry, rz], R = Rz(rz) * Ry(ry) * Rx(rx),
// a part-local point x sits at R x + t. Actions are component-wise deltas: p + a.
// All pose math lives here so every module (execution, sweeps, metrics, rendering)
// agrees on one convention.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>

namespace cadmate {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;

// Six numbers: translation then XYZ Euler angles (radians). Used for poses and actions.
using Pose = std::array<double, 6>;
using Action = Pose;

struct RigidTransform {
    Mat3 R = Mat3::Identity();
    Vec3 t = Vec3::Zero();
    Vec3 apply(const Vec3& x) const { return R * x + t; }
};

// R = Rz(rz) * Ry(ry) * Rx(rx) (Blender's default 'XYZ' Euler mode).
Mat3 euler_xyz_matrix(double rx, double ry, double rz);
RigidTransform pose_transform(const Pose& p);

// p + a, component-wise.
Pose add(const Pose& p, const Action& a);
// p + s * a: the pose at parameter s in [0,1] along an action (linear keyframes).
Pose lerp_action(const Pose& p, const Action& a, double s);

// Wrap an angle into (-pi, pi].
double wrap_angle(double a);

// |t_a - t_b| (Euclidean).
double translation_distance(const Pose& a, const Pose& b);
// |wrap(r_a - r_b)|: Euclidean norm of the per-axis wrapped Euler differences (SPEC 6).
double euler_wrapped_distance(const Pose& a, const Pose& b);
// Geodesic angle between the two rotations, in [0, pi] (SPEC 6 option).
double geodesic_angle(const Pose& a, const Pose& b);

bool all_finite(const Pose& p);

}  // namespace cadmate
