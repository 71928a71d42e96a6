#include "model/vision/vision_positions.hpp"

#include <algorithm>
#include <cmath>

namespace cadmate::model {

std::vector<std::array<int, 2>> vision_patch_coords(const GridThw& g, int merge) {
    std::vector<std::array<int, 2>> out;
    out.reserve(static_cast<std::size_t>(g.patches()));
    for (int t = 0; t < g.t; ++t)
        for (int bh = 0; bh < g.h / merge; ++bh)
            for (int bw = 0; bw < g.w / merge; ++bw)
                for (int mh = 0; mh < merge; ++mh)
                    for (int mw = 0; mw < merge; ++mw) out.push_back({bh * merge + mh, bw * merge + mw});
    return out;
}

std::vector<float> linspace_f32(float start, float end, int steps) {
    std::vector<float> v(static_cast<std::size_t>(std::max(steps, 0)));
    if (steps == 1) v[0] = start;
    if (steps <= 1) return v;
    const float step = (end - start) / static_cast<float>(steps - 1);
    const int half = steps / 2;
    for (int i = 0; i < steps; ++i)
        v[static_cast<std::size_t>(i)] = i < half ? start + step * static_cast<float>(i)
                                                  : end - step * static_cast<float>(steps - i - 1);
    return v;
}

std::vector<PosTaps> vision_pos_taps(const GridThw& g, int side, int merge) {
    const std::vector<float> hs = linspace_f32(0.0f, static_cast<float>(side - 1), g.h);
    const std::vector<float> ws = linspace_f32(0.0f, static_cast<float>(side - 1), g.w);
    std::vector<PosTaps> out;
    out.reserve(static_cast<std::size_t>(g.patches()));
    for (const auto& [r, c] : vision_patch_coords(g, merge)) {
        const float y = hs[static_cast<std::size_t>(r)], x = ws[static_cast<std::size_t>(c)];
        const int y0 = static_cast<int>(y), x0 = static_cast<int>(x);  // .int(): truncation
        const int y1 = std::min(y0 + 1, side - 1), x1 = std::min(x0 + 1, side - 1);
        const float dy = y - static_cast<float>(y0), dx = x - static_cast<float>(x0);
        PosTaps p;
        p.row = {y0 * side + x0, y0 * side + x1, y1 * side + x0, y1 * side + x1};
        p.weight = {(1 - dy) * (1 - dx), (1 - dy) * dx, dy * (1 - dx), dy * dx};
        out.push_back(p);
    }
    return out;
}

void vision_rope(float* head, int head_dim, int row, int col, const std::vector<float>& inv_freq) {
    const int quarter = head_dim / 4, half = head_dim / 2;
    for (int i = 0; i < half; ++i) {
        const float pos = static_cast<float>(i < quarter ? row : col);
        const float a = pos * inv_freq[static_cast<std::size_t>(i % quarter)];
        const float cs = std::cos(a), sn = std::sin(a);
        // The angle list is [row freqs, col freqs] twice: element i and i + half share it.
        const float x1 = head[i], x2 = head[i + half];
        head[i] = x1 * cs - x2 * sn;
        head[i + half] = x2 * cs + x1 * sn;
    }
}

}  // namespace cadmate::model
