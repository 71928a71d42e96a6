// Poses along an action for the sweep (SPEC 1, 5), shared by the CPU sweep and the GPU pose
// integration kernel: the dense schedule of checked poses and each pose's rigid transform.
// sin and cos are evaluated here with plain IEEE arithmetic (Cody-Waite reduction by pi/2 and
// fdlibm's minimax kernels, within 1-2 ulp of libm), because the C library's and CUDA's
// implementations differ in the last bits: with these, both engines test bit-identical
// transforms.
#pragma once

#include "sweep/hd/hd_vec.hpp"

namespace cadmate::hd {

struct SinCos {
    double s, c;
};

CADMATE_HD SinCos sincos_portable(double x) {
    if (!(fabs(x) <= 1e300)) return {x - x, x - x};  // inf, nan -> nan
    // Beyond 1e6 rad, first reduce exactly by the double nearest 2 pi (fmod is exact in IEEE
    // arithmetic): deterministic, and such angles carry no meaningful phase anyway.
    if (fabs(x) > 1e6) x = fmod(x, 6.28318530717958647692);
    constexpr double kTwoOverPi = 6.36619772367581382433e-01;
    constexpr double kPio2Hi = 1.57079632673412561417e+00;  // first 33 bits of pi/2
    constexpr double kPio2Lo = 6.07710050650619224932e-11;  // pi/2 - kPio2Hi
    const double k = floor(x * kTwoOverPi + 0.5);
    const double r = (x - k * kPio2Hi) - k * kPio2Lo;  // |r| <= pi/4 (+ rounding)
    const double z = r * r;
    // fdlibm __kernel_sin / __kernel_cos coefficients.
    const double sr = 8.33333333332248946124e-03 +
                      z * (-1.98412698298579493134e-04 +
                           z * (2.75573137070700676789e-06 + z * (-2.50507602534068634195e-08 + z * 1.58969099521155010221e-10)));
    const double sin_r = r + (z * r) * (-1.66666666666666324348e-01 + z * sr);
    const double cr = z * (4.16666666666666019037e-02 +
                           z * (-1.38888888888741095749e-03 +
                                z * (2.48015872894767294178e-05 +
                                     z * (-2.75573143513906633035e-07 +
                                          z * (2.08757232129817482790e-09 + z * -1.13596475577881948265e-11)))));
    const double hz = 0.5 * z, w = 1.0 - hz;
    const double cos_r = w + (((1.0 - w) - hz) + z * cr);
    const long long q = (long long)k & 3;
    switch (q) {
        case 0: return {sin_r, cos_r};
        case 1: return {cos_r, -sin_r};
        case 2: return {-sin_r, -cos_r};
        default: return {-cos_r, sin_r};
    }
}

// R = Rz(rz) * Ry(ry) * Rx(rx) of SPEC 1, written out.
CADMATE_HD M3 euler_xyz(double rx, double ry, double rz) {
    const SinCos X = sincos_portable(rx), Y = sincos_portable(ry), Z = sincos_portable(rz);
    const double cx = X.c, sx = X.s, cy = Y.c, sy = Y.s, cz = Z.c, sz = Z.s;
    return {{cz * cy, cz * sy * sx - sz * cx, cz * sy * cx + sz * sx,  //
             sz * cy, sz * sy * sx + cz * cx, sz * sy * cx - cz * sx,  //
             -sy, cy * sx, cy * cx}};
}

// Pose [tx, ty, tz, rx, ry, rz] -> its rigid transform.
CADMATE_HD Rigid pose_rigid(const double p[6]) { return Rigid{euler_xyz(p[3], p[4], p[5]), V3{p[0], p[1], p[2]}}; }

// Largest displacement of any point of a part of bounding radius `radius` along action a
// (s in [0, 1]): |dt| + (|drx| + |dry| + |drz|) * radius (the rotation between the start and
// the end of an Euler-linear action is at most the sum of the three angles).
CADMATE_HD double action_displacement_bound(const double a[6], double radius) {
    const double dt = sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
    return dt + (fabs(a[3]) + fabs(a[4]) + fabs(a[5])) * radius;
}

// Dense schedule of one action: poses at s = k / n, k = 0..n, no point moving more than
// `step` between consecutive ones.
CADMATE_HD double action_steps(double bound, double step) {
    const double n = ceil(bound / step);
    return n < 1 ? 1 : n;
}

// The pose at s along action a from pose p: p + s a, component-wise.
CADMATE_HD void lerp_pose(const double p[6], const double a[6], double s, double out[6]) {
    for (int i = 0; i < 6; ++i) out[i] = p[i] + s * a[i];
}

}  // namespace cadmate::hd
