#include "synth/families.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "synth/planar.hpp"

namespace cadmate::synth {

namespace {

int ceil_div(int a, int b) { return (a + b - 1) / b; }

// Gear tessellation: q root segments per tooth, w of them under the tooth.
struct GearTess {
    int q, w, N;
};
GearTess gear_tess(const GearSpec& g, const Tess& t) {
    GearTess gt;
    gt.q = std::max(3, ceil_div(t.hole, g.teeth));
    gt.w = std::max(1, gt.q / 2);
    gt.N = g.teeth * gt.q;
    return gt;
}

struct FlangeTess {
    int a, b, nh;  // rim and bore segments per sector, bolt-hole segments
};
FlangeTess flange_tess(const FlangeSpec& f, const Tess& t) {
    return {std::max(2, ceil_div(t.peg, f.bolts)), std::max(2, ceil_div(t.hole, f.bolts)), t.bolt};
}

HeightField tessellated_hf(const HfSpec& spec, const Tess& t) {
    HeightField hf = spec.hf;
    for (auto& c : hf.cells)
        if (c.hole_r > 0) c.hole_n = t.hole;
    if (spec.divide_x > 0 && t.div > 1) {
        if (hf.cols() != 1) throw std::logic_error("synth: divide_x needs a one-column height field");
        const double x0 = hf.xs[0], x1 = hf.xs[1];
        std::vector<double> xs;
        for (int k = 0; k <= t.div; ++k) xs.push_back(k == t.div ? x1 : x0 + (x1 - x0) * double(k) / t.div);
        std::vector<HfCell> column;
        for (int j = 0; j < hf.rows(); ++j) column.push_back(hf.at(0, j));
        hf.resize(xs, hf.ys);
        for (int j = 0; j < hf.rows(); ++j)
            for (int i = 0; i < hf.cols(); ++i) hf.at(i, j) = column[size_t(j)];
    }
    return hf;
}

int lathe_segments(const LatheSpec& l, const Tess& t) { return l.closed ? t.hole : t.peg; }

BuiltPart build_gear(const GearSpec& g, const Tess& t) {
    const GearTess gt = gear_tess(g, t);
    const int N = gt.N;
    const double rho_b = polygon_vertex_radius(g.r_bore, N, true);
    if (!(rho_b < 0.9 * g.r_root && g.r_root < g.r_tip)) throw std::logic_error("synth: bad gear radii");
    Face2D f;
    for (int k = 0; k < N; ++k) f.pts.push_back(rho_b * unit_circle_point(k, N));
    for (int k = 0; k < N; ++k) f.pts.push_back(g.r_root * unit_circle_point(k, N));
    auto bore = [&](int k) { return uint32_t(((k % N) + N) % N); };
    auto root = [&](int k) { return uint32_t(N + ((k % N) + N) % N); };
    for (int k = 0; k < N; ++k) {
        f.tris.push_back({bore(k), root(k), root(k + 1)});
        f.tris.push_back({bore(k), root(k + 1), bore(k + 1)});
    }
    std::vector<uint32_t> outer;
    for (int tooth = 0; tooth < g.teeth; ++tooth) {
        const int a = tooth * gt.q;
        const double centre = 2.0 * M_PI * (a + 0.5 * gt.w) / N;
        std::vector<uint32_t> tip;
        for (int m = 0; m <= gt.w; ++m) {
            const double ang = centre + (2.0 * M_PI * (a + m) / N - centre) * g.taper;
            tip.push_back(uint32_t(f.pts.size()));
            f.pts.push_back(g.r_tip * V2(std::cos(ang), std::sin(ang)));
        }
        for (int m = 0; m < gt.w; ++m) {
            f.tris.push_back({root(a + m), tip[size_t(m)], tip[size_t(m + 1)]});
            f.tris.push_back({root(a + m), tip[size_t(m + 1)], root(a + m + 1)});
        }
        outer.push_back(root(a));
        outer.insert(outer.end(), tip.begin(), tip.end());
        for (int k = a + gt.w; k < a + gt.q; ++k) outer.push_back(root(k));
    }
    std::vector<uint32_t> inner;
    for (int k = N - 1; k >= 0; --k) inner.push_back(bore(k));
    f.loops = {outer, inner};
    BuiltPart b;
    b.solid = extrude(f, 0.0, g.thickness);
    b.holes.push_back({V3(0, 0, 0), V3::UnitZ(), V3::UnitX(), g.r_bore, N, g.thickness});
    return b;
}

BuiltPart build_flange(const FlangeSpec& fl, const Tess& t) {
    const FlangeTess ft = flange_tess(fl, t);
    const int k = fl.bolts, nr = k * ft.a, nb = k * ft.b, nh = ft.nh;
    const double rho_b = polygon_vertex_radius(fl.r_bore, nb, true);
    const double rho_h = polygon_vertex_radius(fl.r_bolt, nh, true);
    // Each bolt hole must sit strictly inside its sector (bore, rim and both radial lines).
    const double half = M_PI / k;
    if (!(fl.r_bolt_circle - rho_h > rho_b * 1.05 && fl.r_bolt_circle + rho_h < 0.95 * fl.r_outer * std::cos(M_PI / nr) &&
          rho_h < 0.9 * fl.r_bolt_circle * std::sin(half)))
        throw std::logic_error("synth: bolt holes do not fit the flange");
    Face2D f;
    for (int j = 0; j < nr; ++j) f.pts.push_back(fl.r_outer * unit_circle_point(j, nr));
    for (int j = 0; j < nb; ++j) f.pts.push_back(rho_b * unit_circle_point(j, nb));
    auto rim = [&](int j) { return uint32_t(j % nr); };
    auto bore = [&](int j) { return uint32_t(nr + j % nb); };
    BuiltPart b;
    b.holes.push_back({V3(0, 0, 0), V3::UnitZ(), V3::UnitX(), fl.r_bore, nb, fl.thickness});
    std::vector<std::vector<uint32_t>> bolt_loops;
    for (int s = 0; s < k; ++s) {
        const double beta = 2.0 * M_PI * (s + 0.5) / k;
        const V2 c = fl.r_bolt_circle * V2(std::cos(beta), std::sin(beta));
        std::vector<uint32_t> hole;
        for (int q = 0; q < nh; ++q) {
            hole.push_back(uint32_t(f.pts.size()));
            f.pts.push_back(c + rho_h * unit_circle_point(q, nh));
        }
        std::vector<uint32_t> sector = {bore(s * ft.b)};
        for (int j = s * ft.a; j <= (s + 1) * ft.a; ++j) sector.push_back(rim(j));
        for (int j = (s + 1) * ft.b; j > s * ft.b; --j) sector.push_back(bore(j));
        const auto tris = triangulate_ring(f.pts, sector, hole, c);
        f.tris.insert(f.tris.end(), tris.begin(), tris.end());
        bolt_loops.emplace_back(hole.rbegin(), hole.rend());
        b.holes.push_back({V3(c.x(), c.y(), 0), V3::UnitZ(), V3::UnitX(), fl.r_bolt, nh, fl.thickness});
    }
    std::vector<uint32_t> outer, inner;
    for (int j = 0; j < nr; ++j) outer.push_back(rim(j));
    for (int j = nb - 1; j >= 0; --j) inner.push_back(bore(j));
    f.loops = {outer, inner};
    f.loops.insert(f.loops.end(), bolt_loops.begin(), bolt_loops.end());
    b.solid = extrude(f, 0.0, fl.thickness);
    return b;
}

}  // namespace

Tess tess_for(int segments) {
    const int s = std::clamp(segments, 8, 4096);
    Tess t;
    t.peg = s;
    t.hole = 4 * ceil_div(ceil_div(5 * s, 4), 4);
    t.bolt = std::max(8, 4 * ceil_div(ceil_div(3 * s, 4), 4));
    t.div = std::max(1, s / 16);
    return t;
}

BuiltPart build_part(const PartSpec& spec, const Tess& t) {
    BuiltPart b;
    if (const auto* h = std::get_if<HfSpec>(&spec.shape)) {
        const HeightField hf = tessellated_hf(*h, t);
        b.solid = build_heightfield(hf);
        for (int j = 0; j < hf.rows(); ++j)
            for (int i = 0; i < hf.cols(); ++i) {
                const HfCell& c = hf.at(i, j);
                if (!(c.hole_r > 0)) continue;
                const V3 start(0.5 * (hf.xs[size_t(i)] + hf.xs[size_t(i + 1)]),
                               0.5 * (hf.ys[size_t(j)] + hf.ys[size_t(j + 1)]), 0.0);
                b.holes.push_back({start, V3::UnitZ(), V3::UnitX(), c.hole_r, c.hole_n, c.h});
            }
    } else if (const auto* l = std::get_if<LatheSpec>(&spec.shape)) {
        const int n = lathe_segments(*l, t);
        b.solid = build_lathe(l->profile, l->closed, n);
        double zlo = 1e300, zhi = -1e300, r = 0;
        for (const auto& p : l->profile)
            if (p.circumscribed) {
                zlo = std::min(zlo, p.z);
                zhi = std::max(zhi, p.z);
                r = p.r;
            }
        if (r > 0) b.holes.push_back({V3(0, 0, zlo), V3::UnitZ(), V3::UnitX(), r, n, zhi - zlo});
    } else if (const auto* g = std::get_if<GearSpec>(&spec.shape)) {
        b = build_gear(*g, t);
    } else {
        b = build_flange(std::get<FlangeSpec>(spec.shape), t);
    }
    return b;
}

PartDescription describe_part(const PartSpec& spec, const Tess& t) {
    PartDescription d;
    if (const auto* h = std::get_if<HfSpec>(&spec.shape)) {
        const HeightField hf = tessellated_hf(*h, t);
        for (int j = 0; j < hf.rows(); ++j)
            for (int i = 0; i < hf.cols(); ++i) {
                const HfCell& c = hf.at(i, j);
                if (!(c.h > 0)) continue;
                d.cells.push_back({hf.xs[size_t(i + 1)] - hf.xs[size_t(i)], hf.ys[size_t(j + 1)] - hf.ys[size_t(j)],
                                   c.h, c.hole_r, double(c.hole_n)});
            }
    } else if (const auto* l = std::get_if<LatheSpec>(&spec.shape)) {
        for (const auto& p : l->profile) d.profile.push_back({p.r, p.z, p.circumscribed ? 1.0 : 0.0});
        d.profile_n = lathe_segments(*l, t);
        d.profile_closed = l->closed;
    } else if (const auto* g = std::get_if<GearSpec>(&spec.shape)) {
        const GearTess gt = gear_tess(*g, t);
        d.params = {{"teeth", g->teeth}, {"r_bore", g->r_bore}, {"r_root", g->r_root}, {"r_tip", g->r_tip},
                    {"thickness", g->thickness}, {"n_bore", gt.N}};
    } else {
        const auto& f = std::get<FlangeSpec>(spec.shape);
        const FlangeTess ft = flange_tess(f, t);
        d.params = {{"bolts", f.bolts}, {"r_outer", f.r_outer}, {"n_outer", f.bolts * ft.a},
                    {"r_bore", f.r_bore}, {"n_bore", f.bolts * ft.b}, {"r_bolt", f.r_bolt},
                    {"n_bolt", ft.nh}, {"thickness", f.thickness}};
    }
    return d;
}

}  // namespace cadmate::synth
