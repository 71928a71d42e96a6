// Chamfer distance of SPEC 7 (paper eq. 12): CD(X, Y) = mean_x min_y |x - y|^2 +
// mean_y min_x |y - x|^2, squared L2, nearest neighbours from nanoflann k-d trees.
//
// Each CloudIndex also splits its cloud into small clusters (median splits, at most
// kClusterSize points) with their bounding boxes. Sums run cluster by cluster (queries
// close in space follow each other: cache-friendly, and the previous nearest neighbour
// starts each search), and box-to-box distances give a cheap lower bound on CD, which
// lets MMD skip a generated cloud without querying it (docs/metrics.md). Coarser clusters
// (at most 512 points) give the cheapest bound, chamfer_lower_bound.
//
// Distances are computed in float (the clouds' precision), sums in double, always in the
// same order, so a bounded and an unbounded evaluation of one pair give the same bits
// (MMD's pruning relies on that), on any thread count. The cluster order is fixed by the
// points alone (a strict total order on coordinates then input position).
#pragma once

#include <limits>
#include <memory>

#include "metrics/point_cloud.hpp"

namespace cadmate {

// A cloud with its k-d tree and clusters. Movable, not copyable; a moved-from index is
// unusable.
class CloudIndex {
public:
    explicit CloudIndex(const Cloud& points);
    CloudIndex(CloudIndex&&) noexcept;
    CloudIndex& operator=(CloudIndex&&) noexcept;
    ~CloudIndex();

    // The points, in the index's cluster order (a permutation of the input).
    const Cloud& points() const;
    size_t size() const;
    // min over the cloud of |p - q|^2 (float, as nanoflann computes it); +inf when empty.
    float nearest_sq(const Eigen::Vector3f& q) const;

    struct Impl;
    const Impl& impl() const { return *impl_; }

private:
    std::unique_ptr<Impl> impl_;
};

// CD(X, Y). Throws std::invalid_argument when either cloud is empty (CD is undefined).
double chamfer_distance(const CloudIndex& x, const CloudIndex& y);
double chamfer_distance(const Cloud& x, const Cloud& y);  // builds both indexes

// CD(X, Y) if it is <= bound, else +inf, returned as soon as the exact part summed so far
// plus the box bound of the rest proves CD > bound. A finite result equals
// chamfer_distance bit for bit.
double chamfer_distance_bounded(const CloudIndex& x, const CloudIndex& y, double bound);

// A lower bound of chamfer_distance(x, y) from the cluster boxes alone (no k-d tree
// query): each point's nearest distance is at least its box's distance to the nearest box
// of the other cloud. Shrunk by a relative 1e-5 so it stays below the float-rounded CD.
double chamfer_lower_bound(const CloudIndex& x, const CloudIndex& y);

constexpr double kNoBound = std::numeric_limits<double>::infinity();

}  // namespace cadmate
