// Brute-force CPU twin of the fused Chamfer kernel; see chamfer_twin.hpp.
#include "metrics/chamfer_twin.hpp"

#include <oneapi/tbb/parallel_for.h>

#include <limits>

#include "core/pose.hpp"

namespace cadmate {

gpu::PlaceTransform place_transform(const Pose& pose, const Vec3& centre, double side) {
    const RigidTransform tf = pose_transform(pose);
    gpu::PlaceTransform t{};
    for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) t.r[3 * r + c] = tf.R(r, c);
        t.t[r] = tf.t[r];
        t.centre[r] = centre[r];
    }
    t.side = side;
    return t;
}

Cloud place_chamfer_cloud(const gpu::ChamferCloud& c, const std::vector<gpu::PlaceTransform>& tfs) {
    Cloud out(c.count);
    for (uint32_t i = 0; i < c.count; ++i) {
        const gpu::PlaceTransform& T = tfs[c.transform + i / c.per_part];
        const double* p = c.points + 3 * size_t(i);
        Eigen::Vector3f q;
        for (int k = 0; k < 3; ++k) {
            // Spelled out in the order of RigidTransform::apply (R * x + t) and place_points.
            const double rx = T.r[3 * k] * p[0] + T.r[3 * k + 1] * p[1] + T.r[3 * k + 2] * p[2];
            q[k] = float(((rx + T.t[k]) - T.centre[k]) / T.side);
        }
        out[i] = q;
    }
    return out;
}

namespace {

// Sum over a of min over b of |a - b|^2 (float distances, as nanoflann computes them).
double directed(const Cloud& a, const Cloud& b) {
    double sum = 0.0;
    for (const auto& p : a) {
        float best = std::numeric_limits<float>::infinity();
        for (const auto& q : b) {
            float r = 0.0f;
            for (int k = 0; k < 3; ++k) {
                const float d = p[k] - q[k];
                r += d * d;
            }
            best = r < best ? r : best;
        }
        sum += double(best);
    }
    return sum;
}

}  // namespace

std::vector<double> chamfer_batch_cpu(const std::vector<gpu::ChamferCloud>& clouds,
                                      const std::vector<gpu::PlaceTransform>& tfs,
                                      const std::vector<gpu::ChamferPair>& pairs) {
    gpu::validate_chamfer_batch(clouds, tfs.size(), pairs);
    std::vector<Cloud> placed(clouds.size());
    tbb::parallel_for(size_t(0), clouds.size(), [&](size_t i) { placed[i] = place_chamfer_cloud(clouds[i], tfs); });
    std::vector<double> out(pairs.size());
    tbb::parallel_for(size_t(0), pairs.size(), [&](size_t i) {
        const Cloud& x = placed[pairs[i].x];
        const Cloud& y = placed[pairs[i].y];
        out[i] = directed(x, y) / double(x.size()) + directed(y, x) / double(y.size());
    });
    return out;
}

}  // namespace cadmate
