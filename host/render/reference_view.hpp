// The reference view of paper A.1: every candidate camera on both hemispheres (azimuth
// steps of pi/10; SPEC 8's distance and height, +15 above or -15 below) is scored
//   Score  = 0.5 S_vis + 0.5 S_area
//   S_vis  = 0.7 min_i r_i + 0.3 mean_i r_i      r_i: fraction of part i's surface samples
//                                               the camera sees (ray cast, Embree)
//   S_area = A_bbox * sqrt(d_avg)               A_bbox: area of the assembly's 2D bounding
//                                               box in [0,1]^2 image coordinates; d_avg:
//                                               mean camera-to-part-centre distance
// and the best one (first in candidate order on ties) is the reference view.
#pragma once

#include <cstdint>
#include <vector>

#include "data/assembly.hpp"
#include "render/camera.hpp"

namespace cadmate {

struct ReferenceViewOptions {
    int samples_per_part = 256;  // area-uniform surface samples per part
    uint64_t seed = 1;           // the samples' RNG seed (fixed: the same view every run)
    int azimuth_steps = 20;      // 2 pi / 20 = pi / 10
    double radius = kStandardRadius;
    double height = kStandardHeight;  // candidates at +height and -height
};

struct ViewScore {
    double azimuth_rad = 0, height = 0;
    Camera camera;
    double score = 0, s_vis = 0, s_area = 0, a_bbox = 0, d_avg = 0;
    std::vector<double> visible;  // r_i per part (parallel to Assembly::parts; -1: no surface)
};

struct ReferenceView {
    size_t best = 0;
    std::vector<ViewScore> candidates;  // upper hemisphere first, azimuth ascending
    const ViewScore& chosen() const { return candidates.at(best); }
};

// Parts at `poses` (parallel to Assembly::parts; meshes must be loaded).
ReferenceView choose_reference_view(const Assembly& a, const std::vector<Pose>& poses,
                                    const ReferenceViewOptions& options = {});

// Area-uniform points on a mesh surface (part-local), deterministic for a seed.
std::vector<Vec3> surface_samples(const Mesh& m, int count, uint64_t seed);

}  // namespace cadmate
