#include "model/vl/mrope_positions.hpp"

#include <algorithm>
#include <string>

#include "model/common/model_error.hpp"

namespace cadmate::model {

namespace {

std::string grid_str(const GridThw& g) {
    return "(" + std::to_string(g.t) + ", " + std::to_string(g.h) + ", " + std::to_string(g.w) + ")";
}

void refuse_video(int token, std::size_t i, const VisionTokenIds& tok) {
    if (token == tok.video)
        throw ModelError("prompt token " + std::to_string(i) + " is the video token: videos are not supported");
}

}  // namespace

int image_token_count(const GridThw& g, int merge) {
    if (merge < 1) throw ModelError("spatial_merge_size must be >= 1");
    if (g.t < 1 || g.h < 1 || g.w < 1 || g.h % merge != 0 || g.w % merge != 0)
        throw ModelError("image grid " + grid_str(g) + " must be positive with h and w multiples of the merge size " +
                         std::to_string(merge));
    const long long n = g.patches() / (static_cast<long long>(merge) * merge);
    if (n > (1 << 24)) throw ModelError("image grid " + grid_str(g) + " is too large");
    return static_cast<int>(n);
}

std::vector<int> expand_image_placeholders(std::span<const int> ids, std::span<const GridThw> grids,
                                           const VisionTokenIds& tok) {
    std::vector<int> out;
    std::size_t k = 0;
    for (std::size_t i = 0; i < ids.size(); ++i) {
        refuse_video(ids[i], i, tok);
        if (ids[i] != tok.image) {
            out.push_back(ids[i]);
            continue;
        }
        if (i + 1 < ids.size() && ids[i + 1] == tok.image)
            throw ModelError("prompt tokens " + std::to_string(i) + ", " + std::to_string(i + 1) +
                             " are both image tokens: want one placeholder per image (already expanded?)");
        if (k >= grids.size())
            throw ModelError("prompt has more image placeholders than the " + std::to_string(grids.size()) +
                             " image grids given");
        const bool after_start = i > 0 && ids[i - 1] == tok.vision_start;
        const bool before_end = i + 1 < ids.size() && ids[i + 1] == tok.vision_end;
        if (after_start != before_end)
            throw ModelError("image placeholder at prompt token " + std::to_string(i) +
                             " has only one of vision_start / vision_end around it");
        const int n = image_token_count(grids[k], tok.merge);
        if (!after_start) out.push_back(tok.vision_start);
        out.insert(out.end(), static_cast<std::size_t>(n), tok.image);
        if (!after_start) out.push_back(tok.vision_end);
        ++k;
    }
    if (k != grids.size())
        throw ModelError("prompt has " + std::to_string(k) + " image placeholders for " + std::to_string(grids.size()) +
                         " image grids");
    return out;
}

MropePositions mrope_positions(std::span<const int> ids, std::span<const GridThw> grids, const VisionTokenIds& tok) {
    if (ids.empty()) throw ModelError("mrope positions: empty prompt");
    const std::size_t L = ids.size();
    MropePositions m;
    for (auto& p : m.pos) p.resize(L);
    int next = 0;  // the next text position
    std::size_t k = 0;
    for (std::size_t i = 0; i < L;) {
        refuse_video(ids[i], i, tok);
        if (ids[i] != tok.image) {
            for (auto& p : m.pos) p[i] = next;
            ++next;
            ++i;
            continue;
        }
        std::size_t run = i;
        while (run < L && ids[run] == tok.image) ++run;
        const std::size_t have = run - i;
        if (k >= grids.size())
            throw ModelError("prompt token " + std::to_string(i) + ": more images than the " +
                             std::to_string(grids.size()) + " image grids given");
        const GridThw& g = grids[k];
        const int n = image_token_count(g, tok.merge);
        if (have != static_cast<std::size_t>(n))
            throw ModelError("image " + std::to_string(k) + " (grid " + grid_str(g) + ") needs " + std::to_string(n) +
                             " image tokens; the prompt has " + std::to_string(have) + " at token " + std::to_string(i));
        if (i == 0 || ids[i - 1] != tok.vision_start || run >= L || ids[run] != tok.vision_end)
            throw ModelError("image " + std::to_string(k) + " at prompt token " + std::to_string(i) +
                             " is not between vision_start and vision_end");
        const int gh = g.h / tok.merge, gw = g.w / tok.merge;
        m.image_first.push_back(static_cast<int>(i));
        std::size_t r = i;
        for (int t = 0; t < g.t; ++t)
            for (int y = 0; y < gh; ++y)
                for (int x = 0; x < gw; ++x, ++r) {
                    m.pos[0][r] = next + t;
                    m.pos[1][r] = next + y;
                    m.pos[2][r] = next + x;
                    m.image_rows.push_back(static_cast<int>(r));
                }
        next += std::max({g.t, gh, gw});  // the largest position + 1
        i = run;
        ++k;
    }
    if (k != grids.size())
        throw ModelError("prompt has " + std::to_string(k) + " images for " + std::to_string(grids.size()) +
                         " image grids");
    m.rope_delta = next - static_cast<int>(L);
    return m;
}

}  // namespace cadmate::model
