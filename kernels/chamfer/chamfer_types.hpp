// The batch description shared by the fused Chamfer kernel and its CPU twin (plain C++).
//
// A batch is a list of clouds and a list of (X, Y) pairs; the result is CD(X, Y) of SPEC 7
// per pair: mean_x min_y |x - y|^2 + mean_y min_x |y - x|^2. Clouds are not stored placed:
// each is a run of part-local samples (xyz doubles, as host/metrics/surface_sampling draws
// them) and a transform per part, applied where the points are read (in the kernel on the
// GPU), exactly as place_points does on the CPU: ((R x + t) - centre) / side in double,
// then rounded to float. A part cloud and an assembly's union cloud are the same kind of
// thing: the union is all parts' samples with one transform per part.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace cadmate::gpu {

// x -> ((R x + t) - centre) / side; R row-major.
struct PlaceTransform {
    double r[9];
    double t[3];
    double centre[3];
    double side;
};

// `count` points at `points` (3 doubles each; a device pointer for the kernel, a host one
// for the CPU twin). Point i is placed by transforms[transform + i / per_part]: the parts
// of a union cloud are consecutive runs of per_part points.
struct ChamferCloud {
    const double* points = nullptr;
    uint32_t count = 0;
    uint32_t per_part = 0;
    uint32_t transform = 0;
    uint32_t reserved = 0;
};

struct ChamferPair {
    uint32_t x = 0, y = 0;  // indices into the cloud list
};

// Throws std::invalid_argument for an empty cloud (CD is undefined), per_part 0, a pair
// index out of range or transforms running past the list. Both the kernel and the twin
// check with this, so they reject the same batches.
inline void validate_chamfer_batch(const std::vector<ChamferCloud>& clouds, size_t transforms,
                                   const std::vector<ChamferPair>& pairs) {
    for (size_t i = 0; i < clouds.size(); ++i) {
        const ChamferCloud& c = clouds[i];
        const std::string at = "chamfer batch: cloud " + std::to_string(i);
        if (c.count == 0) throw std::invalid_argument(at + " is empty (CD is undefined)");
        if (c.per_part == 0) throw std::invalid_argument(at + " has per_part 0");
        if (!c.points) throw std::invalid_argument(at + " has no points");
        const size_t parts = (size_t(c.count) + c.per_part - 1) / c.per_part;
        if (size_t(c.transform) + parts > transforms)
            throw std::invalid_argument(at + " needs transforms past the end of the list");
    }
    for (size_t i = 0; i < pairs.size(); ++i)
        if (pairs[i].x >= clouds.size() || pairs[i].y >= clouds.size())
            throw std::invalid_argument("chamfer batch: pair " + std::to_string(i) + " names a cloud out of range");
}

}  // namespace cadmate::gpu
