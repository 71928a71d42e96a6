#include "model/vl/vl_row_plan.hpp"

#include <string>
#include <utility>

#include "model/common/model_error.hpp"
#include "model/vl/qwen3vl_cpu.hpp"

namespace cadmate::model {

VisionTokenIds vision_token_ids(const Qwen3VLConfig& c) {
    return {c.image_token_id, c.video_token_id, c.vision_start_token_id, c.vision_end_token_id,
            c.vision.spatial_merge_size};
}

VlRowPlan plan_vl_rows(std::span<const VlPlanChunk> chunks, const std::map<int, VlSeqState>& before,
                       const VisionTokenIds& tok, int hidden) {
    const std::size_t H = static_cast<std::size_t>(hidden);
    VlRowPlan plan;
    std::vector<std::pair<const ImageFeatures*, int>> ds_src;  // (image, token) of each DeepStack row
    int levels = -1;
    for (std::size_t ci = 0; ci < chunks.size(); ++ci) {
        const VlPlanChunk& ch = chunks[ci];
        if (ch.ids.empty()) throw ModelError("forward: chunk " + std::to_string(ci) + " has no ids");
        auto it = plan.after.find(ch.seq);
        if (it == plan.after.end()) {
            const auto b = before.find(ch.seq);
            if (b == before.end()) throw ModelError("forward: chunk " + std::to_string(ci) + " names an unknown sequence");
            it = plan.after.emplace(ch.seq, b->second).first;
        }
        VlSeqState& st = it->second;
        const int first = static_cast<int>(plan.rows.size());
        const int base = st.length + st.rope_delta;  // the chunk's first text position
        if (ch.images.empty()) {
            for (std::size_t i = 0; i < ch.ids.size(); ++i) {
                const int p = base + static_cast<int>(i);
                plan.rows.push_back({ch.seq, st.length + static_cast<int>(i), {p, p, p}, ch.ids[i], nullptr});
            }
        } else {
            std::vector<GridThw> grids;
            for (const ImageFeatures* im : ch.images) {
                if (!im) throw ModelError("forward: chunk " + std::to_string(ci) + " has a null image");
                grids.push_back(im->grid);
            }
            const MropePositions m = mrope_positions(ch.ids, grids, tok);
            for (std::size_t i = 0; i < ch.ids.size(); ++i)
                plan.rows.push_back({ch.seq,
                                     st.length + static_cast<int>(i),
                                     {base + m.pos[0][i], base + m.pos[1][i], base + m.pos[2][i]},
                                     ch.ids[i],
                                     nullptr});
            for (std::size_t k = 0; k < ch.images.size(); ++k) {
                const ImageFeatures& im = *ch.images[k];
                const int n = image_token_count(im.grid, tok.merge);
                const std::string what = "forward: chunk " + std::to_string(ci) + " image " + std::to_string(k);
                if (im.embeds.size() != static_cast<std::size_t>(n) * H)
                    throw ModelError(what + ": embeds hold " + std::to_string(im.embeds.size()) + " floats, want " +
                                     std::to_string(n) + " tokens x " + std::to_string(H));
                const int lv = static_cast<int>(im.deepstack.size());
                if (levels >= 0 && lv != levels)
                    throw ModelError(what + ": " + std::to_string(lv) + " deepstack levels, an earlier image has " +
                                     std::to_string(levels));
                levels = lv;
                for (const auto& d : im.deepstack)
                    if (d.size() != static_cast<std::size_t>(n) * H)
                        throw ModelError(what + ": a deepstack level holds " + std::to_string(d.size()) +
                                         " floats, want " + std::to_string(n) + " tokens x " + std::to_string(H));
                for (int j = 0; j < n; ++j) {
                    const int r = first + m.image_first[k] + j;
                    plan.rows[static_cast<std::size_t>(r)].embed = im.embeds.data() + static_cast<std::size_t>(j) * H;
                    plan.deepstack_rows.push_back(r);
                    ds_src.emplace_back(&im, j);
                }
            }
            st.rope_delta += m.rope_delta;
        }
        st.length += static_cast<int>(ch.ids.size());
    }
    if (levels > 0) {
        const std::size_t n = plan.deepstack_rows.size();
        plan.deepstack_levels = levels;
        plan.deepstack.resize(static_cast<std::size_t>(levels) * n * H);
        for (int l = 0; l < levels; ++l)
            for (std::size_t i = 0; i < n; ++i) {
                const auto& [im, j] = ds_src[i];
                std::copy_n(im->deepstack[static_cast<std::size_t>(l)].data() + static_cast<std::size_t>(j) * H, H,
                            plan.deepstack.data() + (static_cast<std::size_t>(l) * n + i) * H);
            }
    }
    return plan;
}

}  // namespace cadmate::model
