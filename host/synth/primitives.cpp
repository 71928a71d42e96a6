#include "synth/primitives.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "synth/planar.hpp"

namespace cadmate::synth {

namespace {

// Vertex columns of a height field: at every grid node one vertex per distinct height of
// the cells around it (0 included), so faces meeting at a node share vertices.
struct NodeColumns {
    int C, R;
    std::vector<std::vector<std::pair<double, uint32_t>>> levels;  // sorted by z
    std::vector<std::pair<double, uint32_t>>& at(int i, int j) {
        return levels[size_t(j * (C + 1) + i)];
    }
    uint32_t id(int i, int j, double z) {
        for (const auto& [lz, id] : at(i, j))
            if (lz == z) return id;
        throw std::logic_error("synth: height-field node level missing");
    }
};

}  // namespace

Solid build_heightfield(const HeightField& hf) {
    const int C = hf.cols(), R = hf.rows();
    if (C < 1 || R < 1 || hf.cells.size() != size_t(C * R))
        throw std::logic_error("synth: bad height-field grid");
    auto H = [&](int i, int j) { return (i < 0 || j < 0 || i >= C || j >= R) ? 0.0 : hf.at(i, j).h; };

    Solid s;
    NodeColumns nodes{C, R, {}};
    nodes.levels.resize(size_t((C + 1) * (R + 1)));
    for (int j = 0; j <= R; ++j)
        for (int i = 0; i <= C; ++i) {
            // Around-the-node order SW, SE, NE, NW (cyclic).
            const double around[4] = {H(i - 1, j - 1), H(i, j - 1), H(i, j), H(i - 1, j)};
            std::vector<double> zs;
            for (double h : around)
                if (h > 0) zs.push_back(h);
            if (zs.empty()) continue;
            zs.push_back(0.0);
            std::sort(zs.begin(), zs.end());
            zs.erase(std::unique(zs.begin(), zs.end()), zs.end());
            for (size_t k = 0; k + 1 < zs.size(); ++k) {
                const double mid = 0.5 * (zs[k] + zs[k + 1]);
                int flips = 0;
                for (int q = 0; q < 4; ++q) flips += (around[q] > mid) != (around[(q + 1) % 4] > mid);
                if (flips == 4)
                    throw std::logic_error("synth: height-field cells touch only at a corner");
            }
            for (double z : zs) nodes.at(i, j).push_back({z, s.add(V3(hf.xs[size_t(i)], hf.ys[size_t(j)], z))});
        }

    // Top and bottom faces, cell by cell; a holed cell is a ring between its four corners
    // and the hole polygon, so cell boundaries carry only grid nodes (no T-junctions).
    for (int j = 0; j < R; ++j)
        for (int i = 0; i < C; ++i) {
            const HfCell& c = hf.at(i, j);
            if (!(c.h > 0)) continue;
            const uint32_t t00 = nodes.id(i, j, c.h), t10 = nodes.id(i + 1, j, c.h),
                           t11 = nodes.id(i + 1, j + 1, c.h), t01 = nodes.id(i, j + 1, c.h);
            const uint32_t b00 = nodes.id(i, j, 0), b10 = nodes.id(i + 1, j, 0),
                           b11 = nodes.id(i + 1, j + 1, 0), b01 = nodes.id(i, j + 1, 0);
            if (!(c.hole_r > 0)) {
                s.tri(t00, t10, t11);
                s.tri(t00, t11, t01);
                s.tri(b00, b11, b10);
                s.tri(b00, b01, b11);
                continue;
            }
            const int n = c.hole_n;
            if (n < 8 || n % 4 != 0) throw std::logic_error("synth: hole segments must be a multiple of 4, >= 8");
            const double x0 = hf.xs[size_t(i)], x1 = hf.xs[size_t(i + 1)];
            const double y0 = hf.ys[size_t(j)], y1 = hf.ys[size_t(j + 1)];
            const V2 centre(0.5 * (x0 + x1), 0.5 * (y0 + y1));
            const double rho = polygon_vertex_radius(c.hole_r, n, true);
            if (!(rho < 0.999 * 0.5 * std::min(x1 - x0, y1 - y0)))
                throw std::logic_error("synth: hole does not fit its cell");
            std::vector<V2> pts = {V2(x0, y0), V2(x1, y0), V2(x1, y1), V2(x0, y1)};
            std::vector<uint32_t> ring_top(static_cast<size_t>(n)), ring_bot(static_cast<size_t>(n));
            for (int k = 0; k < n; ++k) {
                const V2 p = centre + rho * unit_circle_point(k, n);
                pts.push_back(p);
                ring_top[size_t(k)] = s.add(V3(p.x(), p.y(), c.h));
                ring_bot[size_t(k)] = s.add(V3(p.x(), p.y(), 0.0));
            }
            std::vector<uint32_t> outer = {0, 1, 2, 3}, inner;
            for (int k = 0; k < n; ++k) inner.push_back(uint32_t(4 + k));
            const auto tris = triangulate_ring(pts, outer, inner, centre);
            const uint32_t top_c[4] = {t00, t10, t11, t01}, bot_c[4] = {b00, b10, b11, b01};
            auto top = [&](uint32_t l) { return l < 4 ? top_c[l] : ring_top[l - 4]; };
            auto bot = [&](uint32_t l) { return l < 4 ? bot_c[l] : ring_bot[l - 4]; };
            for (const auto& t : tris) {
                s.tri(top(t[0]), top(t[1]), top(t[2]));
                s.tri(bot(t[0]), bot(t[2]), bot(t[1]));
            }
            // Hole wall: the solid sees the hole loop clockwise; normals point into the hole.
            for (int k = 0; k < n; ++k) {
                const size_t a = size_t((k + 1) % n), b = size_t(k);
                s.quad(ring_bot[a], ring_bot[b], ring_top[b], ring_top[a]);
            }
        }

    // Vertical walls wherever neighbouring heights differ, facing the lower side. A wall
    // spans two node columns and uses every level present on them (zipper triangulation),
    // so walls meeting at a node share their vertical edges.
    auto wall = [&](int si, int sj, int ei, int ej, double lo, double hi) {
        std::vector<std::pair<double, uint32_t>> L, Rt;
        for (const auto& lv : nodes.at(si, sj))
            if (lv.first >= lo && lv.first <= hi) L.push_back(lv);
        for (const auto& lv : nodes.at(ei, ej))
            if (lv.first >= lo && lv.first <= hi) Rt.push_back(lv);
        size_t a = 0, b = 0;
        while (a + 1 < L.size() || b + 1 < Rt.size()) {
            const bool right = b + 1 < Rt.size() && (a + 1 == L.size() || Rt[b + 1].first <= L[a + 1].first);
            if (right) {
                s.tri(L[a].second, Rt[b].second, Rt[b + 1].second);
                ++b;
            } else {
                s.tri(L[a].second, Rt[b].second, L[a + 1].second);
                ++a;
            }
        }
    };
    for (int j = 0; j < R; ++j)
        for (int i = 0; i <= C; ++i) {  // x = xs[i], between cells (i-1, j) and (i, j)
            const double hl = H(i - 1, j), hr = H(i, j);
            if (hl == hr) continue;
            if (hl > hr) wall(i, j, i, j + 1, hr, hl);   // going +y, higher cell on the left
            else wall(i, j + 1, i, j, hl, hr);
        }
    for (int j = 0; j <= R; ++j)
        for (int i = 0; i < C; ++i) {  // y = ys[j], between cells (i, j-1) and (i, j)
            const double hb = H(i, j - 1), ht = H(i, j);
            if (hb == ht) continue;
            if (ht > hb) wall(i, j, i + 1, j, hb, ht);   // going +x, higher cell on the left
            else wall(i + 1, j, i, j, ht, hb);
        }
    return s;
}

Solid build_lathe(const std::vector<ProfilePoint>& profile, bool closed, int n) {
    if (n < 3 || profile.size() < 3) throw std::logic_error("synth: bad lathe profile");
    Solid s;
    struct Ring {
        bool pole;
        std::vector<uint32_t> ids;
    };
    std::vector<Ring> rings;
    for (size_t p = 0; p < profile.size(); ++p) {
        const auto& pp = profile[p];
        const bool end = !closed && (p == 0 || p + 1 == profile.size());
        if (end != (pp.r == 0.0)) throw std::logic_error("synth: lathe poles must be exactly the open ends");
        Ring ring{pp.r == 0.0, {}};
        if (ring.pole) {
            ring.ids.push_back(s.add(V3(0, 0, pp.z)));
        } else {
            const double rho = polygon_vertex_radius(pp.r, n, pp.circumscribed);
            for (int k = 0; k < n; ++k) {
                const V2 u = unit_circle_point(k, n);
                ring.ids.push_back(s.add(V3(rho * u.x(), rho * u.y(), pp.z)));
            }
        }
        rings.push_back(std::move(ring));
    }
    const size_t segs = closed ? rings.size() : rings.size() - 1;
    for (size_t p = 0; p < segs; ++p) {
        const Ring& A = rings[p];
        const Ring& B = rings[(p + 1) % rings.size()];
        for (int k = 0; k < n; ++k) {
            const size_t k0 = size_t(k), k1 = size_t((k + 1) % n);
            if (A.pole && B.pole) throw std::logic_error("synth: lathe segment on the axis");
            if (A.pole) s.tri(A.ids[0], B.ids[k1], B.ids[k0]);
            else if (B.pole) s.tri(A.ids[k0], A.ids[k1], B.ids[0]);
            else s.quad(A.ids[k0], A.ids[k1], B.ids[k1], B.ids[k0]);
        }
    }
    return s;
}

Solid extrude(const Face2D& face, double z0, double z1) {
    check_ccw(face.pts, face.tris, "extruded face");
    Solid s;
    std::vector<uint32_t> bot(face.pts.size()), top(face.pts.size());
    for (size_t i = 0; i < face.pts.size(); ++i) {
        bot[i] = s.add(V3(face.pts[i].x(), face.pts[i].y(), z0));
        top[i] = s.add(V3(face.pts[i].x(), face.pts[i].y(), z1));
    }
    for (const auto& t : face.tris) {
        s.tri(top[t[0]], top[t[1]], top[t[2]]);
        s.tri(bot[t[0]], bot[t[2]], bot[t[1]]);
    }
    for (const auto& loop : face.loops)
        for (size_t k = 0; k < loop.size(); ++k) {
            const uint32_t a = loop[k], b = loop[(k + 1) % loop.size()];
            s.quad(bot[a], bot[b], top[b], top[a]);
        }
    return s;
}

}  // namespace cadmate::synth
