// The paper's D.1 metrics for one assembly and one generated set (SPEC 7):
// normalisation by the GT assembly's box, per-part CD and PA, assembly CD on the union of
// the parts, MMD over a generated set, and the part-count buckets of Table 1.
//
// Normalisation (docs/metrics.md): every cloud of an assembly, predicted or GT, is mapped
// by x -> (x - c) / s where c and s are the centre and the largest side of the axis-aligned
// box of the GT-posed mesh vertices (the exact box of the assembled meshes, independent of
// the sampling). Subtracting c changes no CD of the assembly with itself; it puts every
// assembly in the same unit box so MMD's cross-assembly CDs compare shapes, not offsets.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "data/assembly.hpp"
#include "metrics/chamfer.hpp"
#include "metrics/point_cloud.hpp"

namespace cadmate {

struct Normalisation {
    Vec3 centre = Vec3::Zero();
    double side = 1.0;
};

// From the GT (final) poses. Throws std::invalid_argument when a part has no mesh or the
// box is degenerate (largest side not > 0) or not finite.
Normalisation gt_normalisation(const Assembly& a);

// Every part's part-local samples (n each, seeded by (assembly id, part id, seed)) and the
// assembly's normalisation: all a pose needs to become clouds.
struct AssemblySamples {
    Normalisation norm;
    std::vector<std::vector<Vec3>> local;  // per part, in Assembly::parts order
};
AssemblySamples sample_assembly(const Assembly& a, size_t n, uint64_t seed);

// Per part, the normalised cloud at `poses` (one per part).
std::vector<Cloud> place_parts(const AssemblySamples& s, const std::vector<Pose>& poses);
std::vector<Cloud> place_parts_gt(const AssemblySamples& s, const Assembly& a);

// The union of the part clouds (the assembly's cloud), part after part.
Cloud union_of_parts(const std::vector<Cloud>& parts);

// Share of parts whose CD is <= tau (paper eq. 13); 0 for no parts.
double part_accuracy(const std::vector<double>& part_cd, double tau);

// Per-part CDs (both clouds of a part under the same normalisation).
std::vector<double> part_chamfer(const std::vector<CloudIndex>& gt_parts, const std::vector<CloudIndex>& pred_parts);

// MMD (paper eq. 11): for each GT cloud g, min over the generated set of CD(g, s).
struct MmdMatch {
    double cd = 0.0;
    size_t index = 0;  // argmin in the generated set; ties go to the lowest index
    size_t tried = 0;  // generated clouds not ruled out by the coarse box bound alone
};
struct MmdOptions {
    // Exact pruning (the result is the same bits as without it): generated clouds are
    // tried in order of their box lower bound (chamfer_lower_bound), the scan stops at the
    // first whose bound exceeds the best CD so far, and each CD stops as soon as it is
    // proven above it (chamfer_distance_bounded).
    bool prune = true;
    // gt[i] and gen[i] belong together (a prediction and its GT): try gen[i] first, it is
    // usually the best and makes the bound tight from the start.
    bool paired = false;
};
// Parallel over the GT clouds (TBB, under whatever thread limit the caller set); each
// GT's scan over the generated set is sequential and in a fixed order, so the result is
// the same for any thread count. Throws std::invalid_argument for an empty generated set.
std::vector<MmdMatch> mmd_matches(const std::vector<CloudIndex>& gt, const std::vector<CloudIndex>& gen,
                                  const MmdOptions& options = {});
double mmd_value(const std::vector<MmdMatch>& matches);  // mean of the minima; NaN when empty

// Table 1's buckets by part count (base included): "2-5", "6-10", "11-15"; nullptr outside.
const char* part_bucket(size_t parts);

struct RowMetrics {
    size_t parts = 0;
    double cd = 0.0, pa = 0.0, mmd_cd = 0.0;
};
struct BucketSummary {
    size_t n = 0;
    double mmd = 0.0, cd_mean = 0.0, cd_median = 0.0, pa = 0.0;  // NaN when n == 0
};
// "all", "2-5", "6-10", "11-15", in that order. PA is the mean of the assemblies' PA;
// the median of an even count is the mean of the middle two.
std::vector<std::pair<std::string, BucketSummary>> summarise_buckets(const std::vector<RowMetrics>& rows);

}  // namespace cadmate
