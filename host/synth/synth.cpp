#include "synth/synth.hpp"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <numeric>
#include <stdexcept>
#include <string>

#include "synth/assemble.hpp"
#include "synth/compose.hpp"
#include "synth/detail.hpp"
#include "synth/placement.hpp"
#include "synth/rng.hpp"

namespace cadmate {

using namespace synth;

namespace {

// Share of assemblies that get a full random rotation instead of a turn about z only.
constexpr double kTiltShare = 0.25;

// Rz(uniform angle), and for kTiltShare of assemblies times a uniform random rotation
// (Shoemake's quaternion method). Always draws the same five numbers.
Mat3 world_rotation(Rng& rng) {
    const double rz = rng.uniform(0.0, 2.0 * M_PI);
    const bool tilt = rng.chance(kTiltShare);
    const double u1 = rng.unit(), u2 = rng.unit(), u3 = rng.unit();
    Mat3 R = euler_xyz_matrix(0, 0, rz);
    if (tilt) {
        const double a = std::sqrt(1 - u1), b = std::sqrt(u1);
        const Eigen::Quaterniond q(b * std::cos(2 * M_PI * u3), a * std::sin(2 * M_PI * u2),
                                   a * std::cos(2 * M_PI * u2), b * std::sin(2 * M_PI * u3));
        R = R * q.normalized().toRotationMatrix();
    }
    return R;
}

size_t part_triangles_at(const PartSpec& spec, int segments) {
    return build_part(spec, tess_for(segments)).solid.t.size();
}

// Segment count whose triangle count is closest to `target` (counts grow with segments).
int segments_for_target(const PartSpec& spec, size_t target) {
    // Doubling, then bisection: never tessellates much finer than the answer.
    int lo = 8, hi = 8;
    while (part_triangles_at(spec, hi) < target) {
        if (hi == 4096) return hi;
        lo = hi + 1;
        hi = std::min(4096, 2 * hi);
    }
    while (lo < hi) {  // smallest s with T(s) >= target
        const int mid = lo + (hi - lo) / 2;
        if (part_triangles_at(spec, mid) >= target) hi = mid;
        else lo = mid + 1;
    }
    if (lo > 8) {
        const size_t above = part_triangles_at(spec, lo) - target;
        const size_t below = target - part_triangles_at(spec, lo - 1);
        if (below < above) return lo - 1;
    }
    return lo;
}

std::string assembly_id(uint64_t seed, int index) {
    std::string n = std::to_string(index);
    if (n.size() < 6) n.insert(0, 6 - n.size(), '0');
    return "synth-" + std::to_string(seed) + "-" + n;
}

}  // namespace

void validate_synth_options(const SynthOptions& o) {
    auto bad = [](const std::string& what) { throw std::invalid_argument("synth options: " + what); };
    if (o.count < 0) bad("count must be >= 0 (got " + std::to_string(o.count) + ")");
    if (o.min_parts < 2 || o.max_parts > 15 || o.min_parts > o.max_parts)
        bad("parts must satisfy 2 <= min <= max <= 15 (got " + std::to_string(o.min_parts) + "-" +
            std::to_string(o.max_parts) + ")");
    if (o.segments < 8 || o.segments > 4096) bad("segments must be in 8..4096 (got " + std::to_string(o.segments) + ")");
    if (o.mesh_ext != "obj" && o.mesh_ext != "ply" && o.mesh_ext != "stl")
        bad("mesh_ext must be obj, ply or stl (got '" + o.mesh_ext + "')");
}

SynthDetail synth_assembly_detail(const SynthOptions& o, int index) {
    validate_synth_options(o);
    if (index < 0) throw std::invalid_argument("synth: assembly index must be >= 0");
    Rng rng = Rng::stream(o.seed, uint64_t(index), kStreamPlan);
    const int N = rng.integer(o.min_parts, o.max_parts);
    const int which = rng.integer(0, int(template_names().size()) - 1);
    const Mat3 Rw = world_rotation(rng);
    const Plan plan = plan_template(which, rng, N);

    std::vector<int> segs(size_t(N), o.segments);
    if (o.part_triangles > 0)
        for (int i = 0; i < N; ++i) segs[size_t(i)] = segments_for_target(plan.parts[size_t(i)].spec, o.part_triangles);
    if (o.triangle_budget > 0) {
        auto capped = [&](int cap) {
            std::vector<int> s = segs;
            for (auto& x : s) x = std::min(x, cap);
            return s;
        };
        int hi = *std::max_element(segs.begin(), segs.end());
        if (plan_triangles(plan, segs) > o.triangle_budget) {
            int lo = 8;  // largest cap in [8, hi] within budget, else 8
            while (lo < hi) {
                const int mid = lo + (hi - lo + 1) / 2;
                if (plan_triangles(plan, capped(mid)) <= o.triangle_budget) lo = mid;
                else hi = mid - 1;
            }
            segs = capped(lo);
        }
    }

    const WorldAssembly world = assemble(plan, segs, Rw);
    Rng place_rng = Rng::stream(o.seed, uint64_t(index), kStreamPlacement);
    const auto placement = place_parts(world.parts, plan.base, plan.order, place_rng);

    // Part ids: a deterministic shuffle so the base is not always Part_0.
    Rng id_rng = Rng::stream(o.seed, uint64_t(index), kStreamIds);
    std::vector<int> id_of(static_cast<size_t>(N));
    std::iota(id_of.begin(), id_of.end(), 0);
    id_rng.shuffle(id_of);  // plan part i is Part_<id_of[i]>, stored at assembly.parts[id_of[i]]
    auto pid = [&](int plan_index) { return "Part_" + std::to_string(id_of[size_t(plan_index)]); };

    SynthDetail d;
    d.template_name = plan.template_name;
    Assembly& a = d.assembly;
    a.id = assembly_id(o.seed, index);
    a.dir = a.id;
    a.base = pid(plan.base);
    a.has_order = true;
    for (int pi : plan.order) a.order.push_back(pid(pi));
    a.parts.resize(size_t(N));
    d.parts.resize(size_t(N));
    for (int i = 0; i < N; ++i) {
        const int slot = id_of[size_t(i)];
        Part& part = a.parts[size_t(slot)];
        part.id = pid(i);
        part.mesh_path = "parts/" + part.id + "." + o.mesh_ext;
        part.mesh = std::make_shared<const Mesh>(world.parts[size_t(i)].mesh);
        part.initial_pose = placement[size_t(i)].initial;
        part.final_pose = placement[size_t(i)].final;
        part.has_trajectory = true;
        part.trajectory = placement[size_t(i)].trajectory;
        SynthPartInfo& info = d.parts[size_t(slot)];
        info.family = plan.parts[size_t(i)].spec.family;
        info.role = plan.parts[size_t(i)].role;
        info.insertion = world.parts[size_t(i)].v;
        info.scale = world.scale;
        info.segments = segs[size_t(i)];
        info.pre_insertion = placement[size_t(i)].pre_insertion;
        info.description = describe_part(plan.parts[size_t(i)].spec, world.parts[size_t(i)].tess);
    }
    for (const auto& f : plan.fits) {
        const WorldHole& h = world.parts[size_t(f.hole_part)].holes.at(size_t(f.hole_index));
        d.fits.push_back({id_of[size_t(f.peg)], id_of[size_t(f.hole_part)], h.start, h.axis, h.u, h.r, h.n, h.length});
    }
    return d;
}

Assembly synth_assembly(const SynthOptions& options, int index) {
    return synth_assembly_detail(options, index).assembly;
}

std::vector<Assembly> synth_dataset(const SynthOptions& options) {
    validate_synth_options(options);
    std::vector<Assembly> out(size_t(options.count));
    tbb::parallel_for(0, options.count, [&](int i) { out[size_t(i)] = synth_assembly(options, i); });
    return out;
}

}  // namespace cadmate
