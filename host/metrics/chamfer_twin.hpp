// The CPU twin of the fused Chamfer kernel (kernels/chamfer/): the same batch description
// (kernels/chamfer/chamfer_types.hpp, host pointers here) and the same semantics, by brute
// force: every cloud placed as place_points does ((R x + t) - centre) / side in double,
// rounded to float), every squared distance in float, per-point minima, sums in double.
// It is the reference the kernel is tested against, and is itself tested against the
// nanoflann chamfer_distance (tests/test_chamfer_gpu.cpp).
#pragma once

#include <vector>

#include "core/pose.hpp"
#include "kernels/chamfer/chamfer_types.hpp"
#include "metrics/point_cloud.hpp"

namespace cadmate {

// The placed float cloud of one ChamferCloud (host points).
Cloud place_chamfer_cloud(const gpu::ChamferCloud& c, const std::vector<gpu::PlaceTransform>& transforms);

// CD per pair, in pair order (parallel over pairs). Throws std::invalid_argument as
// gpu::validate_chamfer_batch does.
std::vector<double> chamfer_batch_cpu(const std::vector<gpu::ChamferCloud>& clouds,
                                      const std::vector<gpu::PlaceTransform>& transforms,
                                      const std::vector<gpu::ChamferPair>& pairs);

// The transform place_points applies for `pose` under a normalisation (centre, side).
gpu::PlaceTransform place_transform(const Pose& pose, const Vec3& centre, double side);

}  // namespace cadmate
