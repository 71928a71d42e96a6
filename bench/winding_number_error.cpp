// How far the hierarchical winding number (hd::winding_number: dipoles for nodes farther than
// 2 radii) strays from the exact one (winding_number_exact: a solid angle per triangle) near
// a part's surface, and how often the gradient-bound certificate (hd::off_surface_ball_outside,
// whose slack kWindingSlack must exceed that error) vouches for balls there. A measurement for
// bench/RESULTS.md, not a unit test: points at a random surface point offset along its face
// normal by +-10^U(-5, -1), one line per mesh. Also the capped winding number's error
// (hd::capped_winding_number, the pair test's exact value near the 0.5 level set: it is exact
// while the hierarchical error stays below 0.5).
//   winding_number_error [POINTS=6000] MESH...
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "core/rng.hpp"
#include "data/mesh_io.hpp"
#include "sweep/hd/hd_queries.hpp"
#include "sweep/part_geometry.hpp"
#include "sweep/surface_queries.hpp"

using namespace cadmate;

int main(int argc, char** argv) {
    if (argc < 3) {
        std::fprintf(stderr, "usage: winding_number_error POINTS MESH...\n");
        return 2;
    }
    const int points = std::atoi(argv[1]);
    for (int ai = 2; ai < argc; ++ai) {
        const auto g = build_part_geometry(load_mesh(argv[ai]));
        const hd::GeomView v = view(*g);
        Rng rng(1);
        double worst = 0, worst_capped = 0;
        int compared = 0, outside = 0;
        const double radii[3] = {0.0025, 0.01, 0.04};
        int vouched[3] = {0, 0, 0};
        for (int i = 0; i < points && !g->tri.empty(); ++i) {
            const auto& t = g->tri[rng.next() % g->tri.size()];
            double a = rng.uniform(), b = rng.uniform();
            if (a + b > 1) a = 1 - a, b = 1 - b;
            const Vec3 n = (g->v[t[1]] - g->v[t[0]]).cross(g->v[t[2]] - g->v[t[0]]);
            if (n.norm() == 0) continue;
            const Vec3 p = g->v[t[0]] + a * (g->v[t[1]] - g->v[t[0]]) + b * (g->v[t[2]] - g->v[t[0]]);
            const Vec3 x = p + (rng.uniform() < 0.5 ? -1 : 1) * std::pow(10.0, rng.uniform(-5, -1)) * n.normalized();
            const double w = hd::winding_number(v, to_hd(x)), exact = winding_number_exact(*g, x);
            worst = std::max(worst, std::abs(w - exact));
            if (!g->boundary.empty())
                worst_capped = std::max(worst_capped, std::abs(hd::capped_winding_number(v, to_hd(x), w) - exact));
            ++compared;
            if (exact >= 0.5) continue;
            ++outside;
            for (int r = 0; r < 3; ++r)
                vouched[r] += hd::off_surface_ball_outside(w, radii[r], hd::winding_gradient_bound(v, to_hd(x), radii[r]));
        }
        std::printf("%s: %zu triangles, %zu boundary edges | max |hierarchical - exact| %.3e over %d points | "
                    "max |capped - exact| %.3e | %d outside, the certificate vouches at radius 0.0025 %d, 0.01 %d, 0.04 %d "
                    "(slack %.2f)\n",
                    argv[ai], g->tri.size(), g->boundary.size(), worst, compared, worst_capped, outside, vouched[0],
                    vouched[1], vouched[2], hd::kWindingSlack);
    }
    return 0;
}
