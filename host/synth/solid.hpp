// Double-precision triangle soup used while building synthetic parts; converted to the
// float cadmate::Mesh only after the whole assembly is normalised (synth.cpp), so no
// rounding happens before the final, exact snapping step.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <vector>

namespace cadmate::synth {

using V2 = Eigen::Vector2d;
using V3 = Eigen::Vector3d;
using Tri = std::array<uint32_t, 3>;

struct Solid {
    std::vector<V3> v;
    std::vector<Tri> t;

    uint32_t add(const V3& p) {
        v.push_back(p);
        return uint32_t(v.size() - 1);
    }
    void tri(uint32_t a, uint32_t b, uint32_t c) { t.push_back({a, b, c}); }
    // Quad a-b-c-d counter-clockwise seen from outside, split along a-c.
    void quad(uint32_t a, uint32_t b, uint32_t c, uint32_t d) {
        tri(a, b, c);
        tri(a, c, d);
    }
    // Append another solid (indices shifted); the parts stay separate shells.
    void append(const Solid& o) {
        const uint32_t base = uint32_t(v.size());
        v.insert(v.end(), o.v.begin(), o.v.end());
        for (const auto& x : o.t) t.push_back({x[0] + base, x[1] + base, x[2] + base});
    }
};

}  // namespace cadmate::synth
