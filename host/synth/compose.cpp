#include "synth/compose.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace cadmate::synth {

namespace {

// ---- part factories (canonical frames: z is the part's axis / thickness direction) ----

PartSpec plate(const std::string& family, const std::vector<double>& xs, const std::vector<double>& ys, double h) {
    HfSpec s;
    s.hf.resize(xs, ys);
    for (auto& c : s.hf.cells) c.h = h;
    return {family, s};
}
HeightField& hf(PartSpec& p) { return std::get<HfSpec>(p.shape).hf; }

// Position of cell (i, j)'s hole in BuiltPart::holes (holed cells in row-major order).
int hole_index(const PartSpec& p, int i, int j) {
    const HeightField& g = std::get<HfSpec>(p.shape).hf;
    int k = 0;
    for (int jj = 0; jj < g.rows(); ++jj)
        for (int ii = 0; ii < g.cols(); ++ii) {
            if (!(g.at(ii, jj).hole_r > 0)) continue;
            if (ii == i && jj == j) return k;
            ++k;
        }
    throw std::logic_error("synth: no hole in that cell");
}

// Pin from z = 0 to L (shaft radius r), optionally with a head of radius head_r above.
PartSpec pin(double r, double L, double head_r, double head_h) {
    LatheSpec l;
    l.profile = {{0, 0}, {r, 0}, {r, L}};
    if (head_r > 0) l.profile.insert(l.profile.end(), {{head_r, L}, {head_r, L + head_h}, {0, L + head_h}});
    else l.profile.push_back({0, L});
    return {"pin", l};
}

// Rod from z0 to z1, optionally with a collar of radius collar_r over [c0, c1].
PartSpec rod(double r, double z0, double z1, double collar_r = 0, double c0 = 0, double c1 = 0) {
    LatheSpec l;
    l.profile = {{0, z0}, {r, z0}};
    if (collar_r > 0) l.profile.insert(l.profile.end(), {{r, c0}, {collar_r, c0}, {collar_r, c1}, {r, c1}});
    l.profile.insert(l.profile.end(), {{r, z1}, {0, z1}});
    return {"rod", l};
}

// Tube z in [0, h]: outer radius R (inscribed polygon), bore r (circumscribed).
PartSpec tube(double R, double r, double h) {
    LatheSpec l;
    l.closed = true;
    l.profile = {{r, 0, true}, {R, 0}, {R, h}, {r, h, true}};
    return {"tube", l};
}

// Flange sized so its bolt holes fit at every tessellation (segments >= 8): worst-case
// polygon factors are 1/cos(pi/12) for the bore, cos(pi/8) for the rim, 1/cos(pi/8) for bolts.
// bolt_share in (0, 1): the bolt radius as a share of the room there is.
FlangeSpec flange(double r_bore, double r_outer, int bolts, double thickness, double bolt_share) {
    FlangeSpec f;
    f.bolts = bolts;
    f.r_outer = r_outer;
    f.r_bore = r_bore;
    f.thickness = thickness;
    const double lo = 1.05 * 1.0353 * r_bore, hi = 0.95 * 0.9239 * r_outer;
    f.r_bolt_circle = 0.5 * (lo + hi);
    const double room = std::min(0.5 * (hi - lo), 0.9 * f.r_bolt_circle * std::sin(M_PI / bolts));
    f.r_bolt = bolt_share * room / 1.0824;
    return f;
}

struct Sleeve {
    PartSpec spec;
    double h = 0;
    std::string role;
};

// Something that slides over a rod of radius r: tube, washer, gear or flange, outer
// radius at most R_max.
Sleeve sleeve(Rng& rng, double r, double R_max) {
    std::vector<int> kinds;
    if (R_max >= 1.35 * r) kinds.insert(kinds.end(), {0, 0, 1});
    if (R_max >= 1.9 * r) kinds.insert(kinds.end(), {2, 2});
    if (R_max >= 2.7 * r) kinds.push_back(3);
    if (kinds.empty()) throw std::logic_error("synth: no room for a sleeve");
    const int kind = rng.pick(kinds);
    Sleeve s;
    if (kind == 0 || kind == 1) {
        const double R = rng.uniform(1.3 * r, std::min(R_max, 3.2 * r));
        s.h = kind == 0 ? rng.uniform(1.0, 4.0) * r : rng.uniform(0.2, 0.5) * r;
        s.spec = tube(R, r, s.h);
        s.role = kind == 0 ? "sleeve" : "washer";
    } else if (kind == 2) {
        GearSpec g;
        g.r_bore = r;
        g.r_tip = rng.uniform(1.9 * r, std::min(R_max, 4.5 * r));
        g.r_root = std::max(1.6 * r, g.r_tip / rng.uniform(1.12, 1.3));
        g.teeth = rng.integer(8, 24);
        g.taper = rng.uniform(0.55, 0.85);
        g.thickness = s.h = rng.uniform(0.8, 2.0) * r;
        s.spec = {"gear", g};
        s.role = "gear";
    } else {
        const double R = rng.uniform(2.7 * r, std::min(R_max, 5.0 * r));
        s.h = rng.uniform(0.6, 1.5) * r;
        const int bolts = rng.integer(4, 8);
        const double share = rng.uniform(0.4, 0.7);
        s.spec = {"flange", flange(r, R, bolts, s.h, share)};
        s.role = "flange";
    }
    return s;
}

// Interleave sequences at random, keeping each one's internal order (uniform over
// interleavings: the next item comes from a sequence with probability ~ its remaining length).
std::vector<int> random_merge(Rng& rng, std::vector<std::vector<int>> seqs) {
    std::vector<int> out;
    std::vector<size_t> pos(seqs.size(), 0);
    for (;;) {
        int remaining = 0;
        for (size_t k = 0; k < seqs.size(); ++k) remaining += int(seqs[k].size() - pos[k]);
        if (remaining == 0) break;
        int pick = rng.integer(0, remaining - 1);
        for (size_t k = 0; k < seqs.size(); ++k) {
            const int left = int(seqs[k].size() - pos[k]);
            if (pick < left) {
                out.push_back(seqs[k][pos[k]++]);
                break;
            }
            pick -= left;
        }
    }
    return out;
}

// Grid lines: optional border, `count` cells of `cell`, optional border.
std::vector<double> lines(double border0, double cell, int count, double border1) {
    std::vector<double> x = {0.0};
    if (border0 > 0) x.push_back(border0);
    for (int k = 0; k < count; ++k) x.push_back(x.back() + cell);
    if (border1 > 0) x.push_back(x.back() + border1);
    return x;
}

int add(Plan& p, PartSpec spec, const std::string& role, const V3& T, const V3& v) {
    PlannedPart pp;
    pp.spec = std::move(spec);
    pp.role = role;
    pp.T = T;
    pp.v = v;
    p.parts.push_back(std::move(pp));
    return int(p.parts.size()) - 1;
}

const V3 kUp = V3::UnitZ();

// ---- templates ---------------------------------------------------------------------------

// Base plate with a grid of holes, 0-2 cover plates stacked flush on it with the same
// holes, pins in the holes. A pin of stage s goes in after the first s covers; only
// last-stage pins have heads. Valid order: covers slide up over the headless pins below
// them (circumscribed holes around inscribed pins); pins slide up through holes; heads
// are above everything.
Plan pinned_plates(Rng& rng, int N) {
    Plan p;
    p.template_name = "pinned_plates";
    const int P = N - 1;
    int nc = 0;
    if (P == 1) nc = rng.chance(0.4) ? 1 : 0;
    else if (P >= 2) nc = rng.integer(0, P >= 4 ? 2 : 1);
    const int pins = P - nc;
    const int need = std::max(pins, 1);
    int R = rng.integer(1, std::min(3, need));
    int C = (need + R - 1) / R;
    if (C > 6) {
        R = (need + 5) / 6;
        C = (need + R - 1) / R;
    }
    const double cw = rng.uniform(1.2, 2.2), ch = rng.uniform(1.2, 2.2);
    const double bx = rng.chance(0.7) ? rng.uniform(0.2, 1.0) : 0.0;
    const double by = rng.chance(0.7) ? rng.uniform(0.2, 1.0) : 0.0;
    const double r = rng.uniform(0.18, 0.32) * std::min(cw, ch);
    const std::vector<double> xs = lines(bx, cw, C, bx), ys = lines(by, ch, R, by);
    const int i0 = bx > 0 ? 1 : 0, j0 = by > 0 ? 1 : 0;
    std::vector<std::pair<int, int>> cells;
    for (int j = 0; j < R; ++j)
        for (int i = 0; i < C; ++i) cells.push_back({i0 + i, j0 + j});
    rng.shuffle(cells);
    const int n_holes = rng.chance(0.6) ? int(cells.size()) : rng.integer(need, int(cells.size()));
    cells.resize(size_t(n_holes));

    const double Tb = rng.uniform(0.4, 1.2);
    std::vector<double> Tc(static_cast<size_t>(nc)), zc(static_cast<size_t>(nc));
    double total = Tb;
    for (int c = 0; c < nc; ++c) {
        Tc[size_t(c)] = rng.uniform(0.3, 0.9);
        zc[size_t(c)] = total;
        total += Tc[size_t(c)];
    }
    PartSpec base = plate("plate", xs, ys, Tb);
    for (const auto& [i, j] : cells) hf(base).at(i, j).hole_r = r;
    p.base = add(p, base, "base plate", V3::Zero(), V3::Zero());
    std::vector<int> covers;
    for (int c = 0; c < nc; ++c) {
        PartSpec cover = plate("plate", xs, ys, Tc[size_t(c)]);
        for (const auto& [i, j] : cells) hf(cover).at(i, j).hole_r = r;
        covers.push_back(add(p, cover, "cover plate", V3(0, 0, zc[size_t(c)]), kUp));
    }
    std::vector<std::vector<int>> stage(size_t(nc + 1));
    const double head_max = 0.46 * std::min(cw, ch);
    for (int k = 0; k < pins; ++k) {
        const auto [i, j] = cells[size_t(k)];
        const int s = rng.integer(0, nc);
        const double top_of_stage = s == 0 ? Tb : zc[size_t(s - 1)] + Tc[size_t(s - 1)];
        double L, head_r = 0, head_h = 0;
        if (s == nc && rng.chance(0.5)) {
            L = total;
            head_r = std::min(rng.uniform(1.3, 1.8) * r, head_max);
            head_h = rng.uniform(0.15, 0.4);
        } else if (s == nc) {
            L = total + (rng.chance(0.5) ? 0.0 : rng.uniform(0.2, 1.5));
        } else {
            L = top_of_stage + rng.uniform(0.15, 1.0) * (total - top_of_stage);
            if (rng.chance(0.3)) L += rng.uniform(0.0, 1.0);
        }
        const V3 at(0.5 * (xs[size_t(i)] + xs[size_t(i + 1)]), 0.5 * (ys[size_t(j)] + ys[size_t(j + 1)]), 0.0);
        const int id = add(p, pin(r, L, head_r, head_h), head_r > 0 ? "headed pin" : "pin", at, kUp);
        stage[size_t(s)].push_back(id);
        p.fits.push_back({id, p.base, hole_index(base, i, j)});
        for (int c = 0; c < nc; ++c)
            if (zc[size_t(c)] < L) p.fits.push_back({id, covers[size_t(c)], hole_index(p.parts[size_t(covers[size_t(c)])].spec, i, j)});
    }
    for (int s = 0; s <= nc; ++s) {
        rng.shuffle(stage[size_t(s)]);
        p.order.insert(p.order.end(), stage[size_t(s)].begin(), stage[size_t(s)].end());
        if (s < nc) p.order.push_back(covers[size_t(s)]);
    }
    return p;
}

// Base plate with 1-3 holes; a shaft in each, with sleeves (tubes, washers, gears,
// flanges) stacked on it from the plate up. Per shaft: shaft first, then sleeves bottom
// to top; shafts interleave freely. A sleeve slides up along its shaft (bore around the
// shaft) and is narrower than half the shaft spacing, so it never meets another stack.
Plan shaft_stack(Rng& rng, int N) {
    Plan p;
    p.template_name = "shaft_stack";
    const int P = N - 1;
    const int S = rng.integer(1, std::min(3, P));
    std::vector<int> count(size_t(S), 0);
    for (int k = 0; k < P - S; ++k) count[size_t(rng.integer(0, S - 1))]++;
    const double cw = rng.uniform(2.0, 3.5), ch = rng.uniform(2.0, 3.5);
    const double bx = rng.chance(0.6) ? rng.uniform(0.3, 1.2) : 0.0, by = rng.chance(0.6) ? rng.uniform(0.3, 1.2) : 0.0;
    const double r = rng.uniform(0.15, 0.28) * std::min(cw, ch);
    const double Tb = rng.uniform(0.5, 1.2);
    const std::vector<double> xs = lines(bx, cw, S, bx), ys = lines(by, ch, 1, by);
    const int i0 = bx > 0 ? 1 : 0, j0 = by > 0 ? 1 : 0;
    PartSpec base = plate("plate", xs, ys, Tb);
    for (int k = 0; k < S; ++k) hf(base).at(i0 + k, j0).hole_r = r;
    p.base = add(p, base, "base plate", V3::Zero(), V3::Zero());
    const double R_max = S > 1 ? 0.49 * cw : rng.uniform(0.49, 0.9) * std::max(cw, ch);
    std::vector<std::vector<int>> seqs;
    for (int k = 0; k < S; ++k) {
        const double cx = 0.5 * (xs[size_t(i0 + k)] + xs[size_t(i0 + k + 1)]);
        const double cy = 0.5 * (ys[size_t(j0)] + ys[size_t(j0 + 1)]);
        double z = Tb;
        std::vector<Sleeve> sl;
        for (int m = 0; m < count[size_t(k)]; ++m) sl.push_back(sleeve(rng, r, R_max));
        std::vector<V3> at;
        for (const auto& s : sl) {
            at.push_back(V3(cx, cy, z));
            z += s.h;
        }
        double L = z + rng.uniform(0.2, 1.5);
        if (sl.empty()) L += rng.uniform(0.5, 2.5);
        const int shaft = add(p, rod(r, 0.0, L), "shaft", V3(cx, cy, 0), kUp);
        p.fits.push_back({shaft, p.base, hole_index(base, i0 + k, j0)});
        std::vector<int> seq = {shaft};
        for (size_t m = 0; m < sl.size(); ++m) {
            const int id = add(p, sl[m].spec, sl[m].role, at[m], kUp);
            p.fits.push_back({shaft, id, 0});
            seq.push_back(id);
        }
        seqs.push_back(seq);
    }
    p.order = random_merge(rng, seqs);
    return p;
}

// The base is a horizontal rod (x axis), optionally with a collar in the middle; sleeves
// slide on from both ends, each side inner to outer (the first one on a side abuts the
// collar or, without one, the first sleeve of the other side). A sleeve leaving along +-x
// passes only over the rod: the parts further out on its side come later in the order.
Plan rod_sleeves(Rng& rng, int N) {
    Plan p;
    p.template_name = "rod_sleeves";
    const int P = N - 1;
    const double r = rng.uniform(0.3, 0.6);
    const bool collar = rng.chance(0.7);
    const double Rc = collar ? rng.uniform(1.5, 2.5) * r : 0.0, c = collar ? rng.uniform(0.15, 0.5) : 0.0;
    const int nl = rng.integer(0, P), nr = P - nl;
    const double R_max = rng.uniform(1.6, 4.0) * r;
    Eigen::Matrix3d z_to_x;  // rotation about y by +90 degrees: canonical z -> template x
    z_to_x << 0, 0, 1, 0, 1, 0, -1, 0, 0;
    std::vector<Sleeve> right, left;
    for (int k = 0; k < nr; ++k) right.push_back(sleeve(rng, r, R_max));
    for (int k = 0; k < nl; ++k) left.push_back(sleeve(rng, r, R_max));
    double xr = c, xl = -c;
    std::vector<double> at_r, at_l;
    for (const auto& s : right) {
        at_r.push_back(xr);
        xr += s.h;
    }
    for (const auto& s : left) {
        xl -= s.h;
        at_l.push_back(xl);
    }
    const double z0 = xl - rng.uniform(0.3, 1.5), z1 = xr + rng.uniform(0.3, 1.5);
    p.base = add(p, rod(r, z0, z1, Rc, -c, c), collar ? "collared rod" : "rod", V3::Zero(), V3::Zero());
    p.parts[size_t(p.base)].R = z_to_x;
    std::vector<int> seq_r, seq_l;
    for (size_t k = 0; k < right.size(); ++k) {
        const int id = add(p, right[k].spec, right[k].role, V3(at_r[k], 0, 0), V3::UnitX());
        p.parts[size_t(id)].R = z_to_x;
        p.fits.push_back({p.base, id, 0});
        seq_r.push_back(id);
    }
    for (size_t k = 0; k < left.size(); ++k) {
        const int id = add(p, left[k].spec, left[k].role, V3(at_l[k], 0, 0), -V3::UnitX());
        p.parts[size_t(id)].R = z_to_x;
        p.fits.push_back({p.base, id, 0});
        seq_l.push_back(id);
    }
    p.order = random_merge(rng, {seq_r, seq_l});
    return p;
}

// Base plate; one or two L-brackets standing on it (foot flush on the plate, leg over
// the plate's end column), pins through foot and plate holes, more pins in the plate
// between the brackets, and with two brackets optionally a top plate resting on both
// legs. Order: a bracket before its pins (the foot holes slide over nothing: pins come
// later), free pins any time, the top plate last, above every head.
Plan bracket_pair(Rng& rng, int N) {
    Plan p;
    p.template_name = "bracket_pair";
    const int P = N - 1;
    const int nb = (P >= 2 && rng.chance(0.8)) ? 2 : 1;
    const int top = (nb == 2 && P >= 3 && rng.chance(0.5)) ? 1 : 0;
    const int pins = P - nb - top;
    int R = rng.integer(1, 3), c1 = rng.integer(1, 2), c2 = nb == 2 ? c1 : 0, cm = rng.integer(0, 3);
    while ((c1 + c2 + cm) * R < pins) {
        if (cm < 4) ++cm;
        else ++R;
    }
    const double cw = rng.uniform(1.2, 2.0), ch = rng.uniform(1.2, 2.0);
    const double bl = rng.uniform(0.25, 0.6), by = rng.uniform(0.2, 0.6);
    const double br = nb == 2 ? bl : rng.uniform(0.2, 0.8);
    const double r = rng.uniform(0.18, 0.3) * std::min(cw, ch);
    const double Tb = rng.uniform(0.4, 1.0), Tf = rng.uniform(0.25, 0.6), H = Tf + rng.uniform(1.0, 3.0);
    const int ncols = c1 + cm + c2;
    const std::vector<double> xs = lines(bl, cw, ncols, br), ys = lines(by, ch, R, by);
    const int C = int(xs.size()) - 1;
    PartSpec base = plate("plate", xs, ys, Tb);
    for (int j = 1; j <= R; ++j)
        for (int i = 1; i <= ncols; ++i) hf(base).at(i, j).hole_r = r;
    p.base = add(p, base, "base plate", V3::Zero(), V3::Zero());

    // Bracket k covers base columns [lo, hi] (its leg column included) at full depth.
    auto bracket = [&](int lo, int hi, int leg) {
        const std::vector<double> bxs(xs.begin() + lo, xs.begin() + hi + 2);
        PartSpec b = plate("bracket", bxs, ys, Tf);
        for (int j = 0; j < hf(b).rows(); ++j) hf(b).at(leg - lo, j).h = H;
        for (int j = 1; j <= R; ++j)
            for (int i = lo; i <= hi; ++i)
                if (i != leg) hf(b).at(i - lo, j).hole_r = r;
        return add(p, b, "bracket", V3(0, 0, Tb), kUp);
    };
    struct Owner {
        int part, lo;
    };
    std::vector<Owner> owner(size_t(C), Owner{-1, 0});
    std::vector<std::vector<int>> seqs;
    const int b1 = bracket(0, c1, 0);
    seqs.push_back({b1});
    for (int i = 1; i <= c1; ++i) owner[size_t(i)] = {b1, 0};
    int b2 = -1;
    if (nb == 2) {
        b2 = bracket(C - 1 - c2, C - 1, C - 1);
        seqs.push_back({b2});
        for (int i = C - 1 - c2; i < C - 1; ++i) owner[size_t(i)] = {b2, C - 1 - c2};
    }
    std::vector<std::pair<int, int>> cells;
    for (int j = 1; j <= R; ++j)
        for (int i = 1; i <= ncols; ++i) cells.push_back({i, j});
    rng.shuffle(cells);
    const double head_max = 0.46 * std::min(cw, ch);
    for (int k = 0; k < pins; ++k) {
        const auto [i, j] = cells[size_t(k)];
        const Owner o = owner[size_t(i)];
        const double seat = o.part >= 0 ? Tb + Tf : Tb;  // top of what the pin goes through
        double L = seat, head_r = 0, head_h = 0;
        if (rng.chance(0.55)) {
            head_r = std::min(rng.uniform(1.3, 1.8) * r, head_max);
            head_h = rng.uniform(0.15, 0.35);
        } else if (rng.chance(0.6)) {
            L += rng.uniform(0.2, 0.6);
        }
        const V3 at(0.5 * (xs[size_t(i)] + xs[size_t(i + 1)]), 0.5 * (ys[size_t(j)] + ys[size_t(j + 1)]), 0.0);
        const int id = add(p, pin(r, L, head_r, head_h), o.part >= 0 ? "bolt" : "pin", at, kUp);
        p.fits.push_back({id, p.base, hole_index(base, i, j)});
        if (o.part >= 0) {
            p.fits.push_back({id, o.part, hole_index(p.parts[size_t(o.part)].spec, i - o.lo, j)});
            (o.part == b1 ? seqs[0] : seqs[1]).push_back(id);
        } else {
            seqs.push_back({id});
        }
    }
    p.order = random_merge(rng, seqs);
    if (top) {
        const int t = add(p, plate("plate", {xs.front(), xs.back()}, {ys.front(), ys.back()}, rng.uniform(0.3, 0.8)),
                          "top plate", V3(0, 0, Tb + H), kUp);
        p.order.push_back(t);
    }
    return p;
}

// Frame with a raised rim and two lower ledges; slats (bars) dropped in side by side,
// resting on the ledges, their ends flush with the rim's inner walls; optionally a top
// plate on the rim. Slats leave straight up past neighbours they only touch; the top
// plate is last.
Plan slatted_panel(Rng& rng, int N) {
    Plan p;
    p.template_name = "slatted_panel";
    const int P = N - 1;
    const int top = (P >= 2 && rng.chance(0.5)) ? 1 : 0;
    const int ns = P - top;
    const double f = rng.uniform(0.4, 0.9), l = rng.uniform(0.3, 0.7), open = rng.uniform(3.0, 7.0);
    const double ws = rng.uniform(0.5, 1.2), g = rng.chance(0.5) ? 0.0 : rng.uniform(0.1, 0.5);
    // Cumulative edges so touching slats (g = 0) share exact coordinates.
    std::vector<double> y0s, y1s;
    double y = f + g;
    for (int k = 0; k < ns; ++k) {
        y0s.push_back(y);
        y1s.push_back(y + ws);
        y = y1s.back() + g;
    }
    const double H = rng.uniform(0.8, 1.5), hl = rng.uniform(0.3, 0.6) * H;
    const double ts = rng.chance(0.6) ? H - hl : rng.uniform(0.5, 0.95) * (H - hl);
    const std::vector<double> xs = {0, f, f + l, f + l + open, f + 2 * l + open, 2 * f + 2 * l + open};
    const std::vector<double> ys = {0, f, y, y + f};
    PartSpec frame = plate("frame", xs, ys, H);
    hf(frame).at(1, 1).h = hl;
    hf(frame).at(2, 1).h = 0;
    hf(frame).at(3, 1).h = hl;
    p.base = add(p, frame, "frame", V3::Zero(), V3::Zero());
    std::vector<int> slats;
    for (int k = 0; k < ns; ++k) {
        HfSpec s;
        s.hf.resize({xs[1], xs[4]}, {y0s[size_t(k)], y1s[size_t(k)]});
        s.hf.cells[0].h = ts;
        s.divide_x = 1;
        slats.push_back(add(p, {"slat", s}, "slat", V3(0, 0, hl), kUp));
    }
    rng.shuffle(slats);
    p.order = slats;
    if (top) p.order.push_back(add(p, plate("plate", {0, xs.back()}, {0, ys.back()}, rng.uniform(0.3, 0.7)), "top plate",
                                   V3(0, 0, H), kUp));
    return p;
}

// Two flanges stacked flush with matching bolt circles, bolts through both, optionally a
// shaft through both bores with sleeves above the top flange (narrower than the bolt
// circle minus the bolt heads). Order: top flange, then shaft (then its sleeves bottom
// to top) and bolts interleaved.
Plan flange_coupling(Rng& rng, int N) {
    Plan p;
    p.template_name = "flange_coupling";
    const int P = N - 1;
    int rem = P - 1;
    const int shaft = (rem >= 1 && rng.chance(0.75)) ? 1 : 0;
    rem -= shaft;
    int m = shaft ? rng.integer(0, std::min(3, rem)) : 0;
    int nbolts = rem - m;
    int k = std::max(nbolts, rng.integer(4, 8));
    const double rb = rng.uniform(0.3, 0.6), R = rng.uniform(3.2, 5.0) * rb;
    const double h1 = rng.uniform(0.6, 1.6) * rb, h2 = rng.uniform(0.6, 1.6) * rb;
    const double bolt_share = rng.uniform(0.4, 0.7), head_f = rng.uniform(1.3, 1.7), head_h = rng.uniform(0.3, 0.7) * rb;
    const bool headed = rng.chance(0.6), protrude = rng.chance(0.4);
    const double protrude_len = rng.uniform(0.2, 0.8) * rb;
    FlangeSpec F;
    double head_r = 0, R_sleeve = 0;
    for (;;) {  // size the flange for k bolts; no room for sleeves -> they become bolts
        F = flange(rb, R, k, h1, bolt_share);
        head_r = headed ? std::min(head_f * F.r_bolt, 0.45 * 2 * F.r_bolt_circle * std::sin(M_PI / k)) : 0.0;
        if (head_r < 1.1 * F.r_bolt) head_r = 0;
        R_sleeve = F.r_bolt_circle - std::max(head_r, F.r_bolt) - 0.05 * rb;
        if (m == 0 || R_sleeve >= 1.35 * rb) break;
        nbolts += m;
        m = 0;
        k = std::max(k, nbolts);
    }
    PartSpec f1{"flange", F};
    p.base = add(p, f1, "flange", V3::Zero(), V3::Zero());
    FlangeSpec F2 = F;
    F2.thickness = h2;
    const int top = add(p, {"flange", F2}, "flange", V3(0, 0, h1), kUp);
    p.order.push_back(top);
    std::vector<std::vector<int>> seqs;
    std::vector<int> sectors(static_cast<size_t>(k));
    for (int s = 0; s < k; ++s) sectors[size_t(s)] = s;
    rng.shuffle(sectors);
    for (int b = 0; b < nbolts; ++b) {
        const int s = sectors[size_t(b)];
        const double beta = 2.0 * M_PI * (s + 0.5) / k;
        const V3 at(F.r_bolt_circle * std::cos(beta), F.r_bolt_circle * std::sin(beta), 0);
        const double L = h1 + h2 + (head_r == 0 && protrude ? protrude_len : 0.0);
        const int id = add(p, pin(F.r_bolt, L, head_r, head_h), head_r > 0 ? "bolt" : "pin", at, kUp);
        p.fits.push_back({id, p.base, 1 + s});
        p.fits.push_back({id, top, 1 + s});
        seqs.push_back({id});
    }
    if (shaft) {
        double z = h1 + h2;
        std::vector<Sleeve> sl;
        std::vector<double> at;
        for (int q = 0; q < m; ++q) {
            sl.push_back(sleeve(rng, rb, R_sleeve));
            at.push_back(z);
            z += sl.back().h;
        }
        const double z0 = rng.chance(0.5) ? 0.0 : -rng.uniform(0.2, 1.0) * rb;
        const int sh = add(p, rod(rb, z0, z + rng.uniform(0.5, 2.5) * rb), "shaft", V3::Zero(), kUp);
        p.fits.push_back({sh, p.base, 0});
        p.fits.push_back({sh, top, 0});
        std::vector<int> seq = {sh};
        for (size_t q = 0; q < sl.size(); ++q) {
            const int id = add(p, sl[q].spec, sl[q].role, V3(0, 0, at[q]), kUp);
            p.fits.push_back({sh, id, 0});
            seq.push_back(id);
        }
        seqs.push_back(seq);
    }
    const auto rest = random_merge(rng, seqs);
    p.order.insert(p.order.end(), rest.begin(), rest.end());
    return p;
}

}  // namespace

const std::vector<std::string>& template_names() {
    static const std::vector<std::string> names = {"pinned_plates", "shaft_stack",  "rod_sleeves",
                                                   "bracket_pair",  "slatted_panel", "flange_coupling"};
    return names;
}

Plan plan_template(int which, Rng& rng, int n_parts) {
    if (n_parts < 2 || n_parts > 15) throw std::invalid_argument("synth: parts per assembly must be in 2..15");
    Plan p;
    switch (which) {
        case 0: p = pinned_plates(rng, n_parts); break;
        case 1: p = shaft_stack(rng, n_parts); break;
        case 2: p = rod_sleeves(rng, n_parts); break;
        case 3: p = bracket_pair(rng, n_parts); break;
        case 4: p = slatted_panel(rng, n_parts); break;
        case 5: p = flange_coupling(rng, n_parts); break;
        default: throw std::invalid_argument("synth: unknown template");
    }
    if (int(p.parts.size()) != n_parts || int(p.order.size()) != n_parts - 1)
        throw std::logic_error("synth: template " + p.template_name + " produced the wrong part count");
    return p;
}

}  // namespace cadmate::synth
