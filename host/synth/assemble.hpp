// From a plan to normalised world geometry: tessellate every part, apply its template
// placement and the whole-assembly rotation, scale and centre the assembly so its
// bounding box is centred at the origin with largest side exactly 10 (SPEC 1), and cut
// each part into a float mesh about its own bounding-box centre (SPEC 2).
//
// Exactness: world coordinates are snapped to multiples of 2^-19 after scaling, so part
// centres are multiples of 2^-20 and part-local coordinates (|x| <= 10) are exactly
// representable in float. Hence local + centre reproduces the snapped world point
// exactly in double: the assembled box is exactly [-5, 5] on its longest axis and
// centred exactly at 0, and every float written to disk is the point used here.
// The snap moves points by at most 2^-20 per axis (~1e-6), far below the collision
// tolerance (SPEC 5 eps = 0.01).
#pragma once

#include <vector>

#include "core/mesh.hpp"
#include "core/pose.hpp"
#include "synth/compose.hpp"

namespace cadmate::synth {

// A hole of a world part (world units and directions).
struct WorldHole {
    Vec3 start, axis, u;
    double r = 0.0;
    int n = 0;
    double length = 0.0;
};

struct WorldPart {
    Mesh mesh;                  // part-local, origin at its bounding-box centre
    Vec3 centre = Vec3::Zero(); // final translation (rotation 0: the world rotation is in the mesh)
    Vec3 v = Vec3::Zero();      // disassembly direction in world, unit (0 for the base)
    Tess tess;
    int segments = 0;
    std::vector<WorldHole> holes;
};

struct WorldAssembly {
    std::vector<WorldPart> parts;  // same indices as Plan::parts
    double scale = 1.0;            // template units -> world units
};

// segments[i]: SynthOptions::segments-like count for part i (see tess_for).
WorldAssembly assemble(const Plan& plan, const std::vector<int>& segments, const Mat3& world_rotation);

// Total triangles of the plan at those segment counts (tessellates, nothing else).
size_t plan_triangles(const Plan& plan, const std::vector<int>& segments);

}  // namespace cadmate::synth
