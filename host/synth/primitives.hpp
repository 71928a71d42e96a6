// Closed, welded, outward-oriented solids from three constructions:
//  - height fields: a rectangular grid of cells, each empty or a block from z = 0 to its
//    own height, optionally with a circular through-hole (plates, L-brackets, frames, bars);
//  - lathes: a polygonal (r, z) profile revolved about z (pins, rods, tubes, collars);
//  - prisms: a triangulated flat face with boundary loops, extruded (gears, flanges).
// Every vertex is shared by all faces that meet there, so mesh_topology() sees a closed
// 2-manifold; flat-face triangles are checked counter-clockwise (planar.hpp argument).
#pragma once

#include <utility>
#include <vector>

#include "synth/solid.hpp"

namespace cadmate::synth {

struct HfCell {
    double h = 0.0;       // 0 = empty
    double hole_r = 0.0;  // > 0: through-hole of nominal radius hole_r at the cell centre
    int hole_n = 0;       // hole polygon vertices (multiple of 4, circumscribed)
};

struct HeightField {
    std::vector<double> xs, ys;  // grid lines, increasing
    std::vector<HfCell> cells;   // row-major: cell (i, j) at j * cols() + i
    int cols() const { return int(xs.size()) - 1; }
    int rows() const { return int(ys.size()) - 1; }
    HfCell& at(int i, int j) { return cells[size_t(j * cols() + i)]; }
    const HfCell& at(int i, int j) const { return cells[size_t(j * cols() + i)]; }
    void resize(std::vector<double> x, std::vector<double> y) {
        xs = std::move(x);
        ys = std::move(y);
        cells.assign(size_t(cols() * rows()), HfCell{});
    }
};

// Throws std::logic_error for configurations that cannot be a 2-manifold (two solid
// cells meeting only at a corner at some height) or a hole that does not fit its cell.
Solid build_heightfield(const HeightField& hf);

struct ProfilePoint {
    double r = 0.0, z = 0.0;
    bool circumscribed = false;  // this ring bounds a hole/bore (see planar.hpp)
};

// Revolve a profile about z with n segments. The profile runs counter-clockwise in the
// (r, z) half-plane (material on its left). Open profiles start and end on the axis
// (r = 0, each a single pole vertex); closed profiles never touch the axis (tubes).
Solid build_lathe(const std::vector<ProfilePoint>& profile, bool closed, int n);

struct Face2D {
    std::vector<V2> pts;
    std::vector<Tri> tris;                      // counter-clockwise
    std::vector<std::vector<uint32_t>> loops;   // boundary loops, material on the left
};

Solid extrude(const Face2D& face, double z0, double z1);

}  // namespace cadmate::synth
