// Small hand-built assemblies shared by the tests (CLI-level: render, report; sweeps: chunk
// certificates on the CPU and the GPU).
#pragma once

#include <memory>
#include <string>

#include "data/assembly.hpp"
#include "mesh_builders.hpp"

namespace cadmate::test_assemblies {

// Base slab Part_0 (6 x 6 x 1) and a peg Part_1 (1 x 1 x 3) that comes down 4 units onto it
// (GT: it rests on the slab's top face).
inline Assembly peg_on_slab(const std::string& id = "peg-on-slab") {
    Assembly a;
    a.id = id;
    a.base = "Part_0";
    Part base, peg;
    base.id = "Part_0";
    base.mesh_path = "parts/Part_0.obj";
    base.mesh = std::make_shared<Mesh>(test_meshes::box(6, 6, 1));
    base.has_trajectory = true;
    peg.id = "Part_1";
    peg.mesh_path = "parts/Part_1.obj";
    peg.mesh = std::make_shared<Mesh>(test_meshes::box(1, 1, 3));
    peg.initial_pose = {0, 0, 6, 0, 0, 0};
    peg.trajectory = {{0, 0, -4, 0, 0, 0}};
    peg.final_pose = {0, 0, 2, 0, 0, 0};
    peg.has_trajectory = true;
    a.parts = {base, peg};
    a.has_order = true;
    a.order = {"Part_1"};
    return a;
}

// The base Part_0 (fixed, at the origin) and Part_1 (the one to move) at `pose`.
inline Assembly two_parts(const std::string& id, const Mesh& fixed, const Mesh& moving, const Pose& pose) {
    Assembly a;
    a.id = id;
    for (int i = 0; i < 2; ++i) {
        Part p;
        p.id = "Part_" + std::to_string(i);
        p.mesh_path = p.id + ".obj";
        p.mesh = std::make_shared<const Mesh>(i == 0 ? fixed : moving);
        p.initial_pose = p.final_pose = i == 0 ? Pose{0, 0, 0, 0, 0, 0} : pose;
        a.parts.push_back(p);
    }
    a.base = "Part_0";
    return a;
}

}  // namespace cadmate::test_assemblies
