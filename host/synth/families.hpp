// Part families of `cadmate synth`: parameters chosen by a template (compose.cpp), and
// the tessellation that turns them into a closed solid (primitives.hpp) plus the hole
// features other parts fit into. Families:
//   plate    height-field plate with circular through-holes (also cover/top plates)
//   bracket  L-profile: a foot with holes and one raised leg column (height field)
//   frame    slatted-panel frame: raised rim, lower ledges, open middle (height field)
//   slat     rectangular bar, subdivided along its length (height field)
//   pin      cylinder, optionally with a head (lathe)
//   rod      long cylinder, optionally with a collar (lathe)
//   tube     annular cylinder: sleeves, spacers, washers (lathe)
//   gear     extruded gear outline with a bore (prism)
//   flange   disk with a bore and a circle of bolt holes (prism)
#pragma once

#include <array>
#include <map>
#include <string>
#include <variant>
#include <vector>

#include "synth/primitives.hpp"

namespace cadmate::synth {

// Segment counts for one part, derived from SynthOptions::segments (see tess_for).
struct Tess {
    int peg = 32;   // pins, rods, flange rims (inscribed polygons)
    int hole = 40;  // holes and bores (circumscribed, multiple of 4)
    int bolt = 24;  // flange bolt holes
    int div = 2;    // slat subdivisions along the length
};
Tess tess_for(int segments);

struct HfSpec {
    HeightField hf;      // hole_n is filled in at tessellation time
    int divide_x = 0;    // > 0: split the single column into Tess::div pieces (slats)
};
struct LatheSpec {
    std::vector<ProfilePoint> profile;
    bool closed = false;  // tubes: closed profile around a bore
};
struct GearSpec {
    int teeth = 12;
    double r_bore = 0.3, r_root = 1.0, r_tip = 1.25, taper = 0.7, thickness = 0.5;
};
struct FlangeSpec {
    int bolts = 4;
    double r_outer = 2.0, r_bore = 0.4, r_bolt_circle = 1.2, r_bolt = 0.2, thickness = 0.4;
};

struct PartSpec {
    std::string family;
    std::variant<HfSpec, LatheSpec, GearSpec, FlangeSpec> shape;
};

// A circular hole of a built part, in the part's canonical frame: the polygon has n
// vertices, vertex 0 in direction u from the axis, edges tangent to the nominal circle of
// radius r; it runs from `start` along `axis` for `length`.
struct HoleFeature {
    V3 start, axis, u;
    double r = 0.0;
    int n = 0;
    double length = 0.0;
};

struct BuiltPart {
    Solid solid;
    std::vector<HoleFeature> holes;  // order: heightfield cells row-major; bore then bolts
};

BuiltPart build_part(const PartSpec& spec, const Tess& tess);

// What a test needs to recompute a part's volume in closed form (canonical units):
// height fields as cells, lathes as their profile, prisms as named parameters.
struct PartDescription {
    std::vector<std::array<double, 5>> cells;     // w, d, h, hole r (0: none), hole n
    std::vector<std::array<double, 3>> profile;   // r, z, circumscribed (0/1)
    int profile_n = 0;
    bool profile_closed = false;
    std::map<std::string, double> params;          // gear / flange parameters and counts
};
PartDescription describe_part(const PartSpec& spec, const Tess& tess);

}  // namespace cadmate::synth
