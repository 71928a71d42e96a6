// Vector math shared by the CPU collision engine and its CUDA kernels (one source, so both
// compute bit-identical verdicts). Plain double-precision structs with explicitly ordered
// arithmetic: no Eigen here, whose vectorised reductions may sum in another order than the
// GPU would. Host code builds with -ffp-contract=off semantics by default on x86-64 (no FMA
// in the baseline ISA); the kernels are built with --fmad=false to match.
#pragma once

#include <math.h>
#include <stddef.h>
#include <stdint.h>

#if defined(__CUDACC__)
#define CADMATE_HD __host__ __device__ inline
#else
#define CADMATE_HD inline
#endif

namespace cadmate::hd {

constexpr double kPi = 3.14159265358979323846;

// The GPU's global clock in ns (for the sweep's per-test deadlines, PairTolerance); 0 on the
// host, where no test has a deadline.
CADMATE_HD unsigned long long device_clock_ns() {
#if defined(__CUDA_ARCH__)
    unsigned long long t;
    asm volatile("mov.u64 %0, %%globaltimer;" : "=l"(t));
    return t;
#else
    return 0;
#endif
}

// A GPU work item's time limit (device_clock_ns; at_ns 0: none), asked once a loop step of
// a long walk; the clock is read every 32nd time. Once passed, it stays passed.
struct Deadline {
    unsigned long long at_ns = 0;
    uint32_t steps = 0;
    bool passed = false;
    CADMATE_HD bool check() {
        if (at_ns != 0 && !passed && (++steps & 31) == 0 && device_clock_ns() > at_ns) passed = true;
        return passed;
    }
};

CADMATE_HD double dmin(double a, double b) { return b < a ? b : a; }  // std::min semantics
CADMATE_HD double dmax(double a, double b) { return a < b ? b : a; }  // std::max semantics
CADMATE_HD double dmin3(double a, double b, double c) { return dmin(dmin(a, b), c); }
CADMATE_HD double dmax3(double a, double b, double c) { return dmax(dmax(a, b), c); }
CADMATE_HD double dclamp(double x, double lo, double hi) { return x < lo ? lo : (hi < x ? hi : x); }

struct V3 {
    double x, y, z;
    CADMATE_HD double operator[](int k) const { return k == 0 ? x : (k == 1 ? y : z); }
};

CADMATE_HD V3 v3(double x, double y, double z) { return V3{x, y, z}; }
CADMATE_HD V3 operator+(V3 a, V3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
CADMATE_HD V3 operator-(V3 a, V3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
CADMATE_HD V3 operator-(V3 a) { return {-a.x, -a.y, -a.z}; }
CADMATE_HD V3 operator*(double s, V3 a) { return {s * a.x, s * a.y, s * a.z}; }
CADMATE_HD V3 operator*(V3 a, double s) { return {a.x * s, a.y * s, a.z * s}; }
CADMATE_HD V3 operator/(V3 a, double s) { return {a.x / s, a.y / s, a.z / s}; }
CADMATE_HD V3& operator+=(V3& a, V3 b) { return a = a + b; }
CADMATE_HD double dot(V3 a, V3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
CADMATE_HD V3 cross(V3 a, V3 b) { return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x}; }
CADMATE_HD double norm2(V3 a) { return dot(a, a); }
CADMATE_HD double norm(V3 a) { return sqrt(norm2(a)); }
CADMATE_HD V3 normalized(V3 a) {
    const double n = norm(a);
    return n > 0 ? a / n : a;
}
CADMATE_HD bool is_zero(V3 a) { return a.x == 0 && a.y == 0 && a.z == 0; }
CADMATE_HD V3 vmin(V3 a, V3 b) { return {dmin(a.x, b.x), dmin(a.y, b.y), dmin(a.z, b.z)}; }
CADMATE_HD V3 vmax(V3 a, V3 b) { return {dmax(a.x, b.x), dmax(a.y, b.y), dmax(a.z, b.z)}; }

// Row-major 3x3.
struct M3 {
    double m[9];
};
CADMATE_HD V3 operator*(const M3& R, V3 x) {
    return {R.m[0] * x.x + R.m[1] * x.y + R.m[2] * x.z, R.m[3] * x.x + R.m[4] * x.y + R.m[5] * x.z,
            R.m[6] * x.x + R.m[7] * x.y + R.m[8] * x.z};
}
// |R| x (entrywise absolute R): the half-widths of a box of half-widths x turned by R.
CADMATE_HD V3 abs_times(const M3& R, V3 x) {
    return {fabs(R.m[0]) * x.x + fabs(R.m[1]) * x.y + fabs(R.m[2]) * x.z,
            fabs(R.m[3]) * x.x + fabs(R.m[4]) * x.y + fabs(R.m[5]) * x.z,
            fabs(R.m[6]) * x.x + fabs(R.m[7]) * x.y + fabs(R.m[8]) * x.z};
}
CADMATE_HD M3 transpose(const M3& R) { return {{R.m[0], R.m[3], R.m[6], R.m[1], R.m[4], R.m[7], R.m[2], R.m[5], R.m[8]}}; }
CADMATE_HD M3 operator*(const M3& A, const M3& B) {
    M3 C;
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
            C.m[3 * i + j] = A.m[3 * i] * B.m[j] + A.m[3 * i + 1] * B.m[3 + j] + A.m[3 * i + 2] * B.m[6 + j];
    return C;
}

// A rigid transform x -> R x + t (part-local -> world).
struct Rigid {
    M3 R;
    V3 t;
};
CADMATE_HD V3 apply(const Rigid& T, V3 x) { return T.R * x + T.t; }

}  // namespace cadmate::hd
