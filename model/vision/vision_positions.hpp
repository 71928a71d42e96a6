// Where each vision token sits, in the order pixel_values lists patches (frame, merge
// block row, merge block column, row and column inside the block), and the two position
// signals Qwen3-VL derives from it: the learned table bilinearly resampled to the grid
// (transformers' fast_pos_embed_interpolate) and the 2-D rotary angles (rot_pos_emb).
#pragma once

#include <array>
#include <vector>

#include "model/vision/vision_config.hpp"

namespace cadmate::model {

// (row, column) of every token of one grid, merge-block order, repeated for each frame.
std::vector<std::array<int, 2>> vision_patch_coords(const GridThw& g, int merge);

// torch.linspace(start, end, steps) in fp32: start + i * step for the first half, end -
// (steps - 1 - i) * step for the rest, step = (end - start) / (steps - 1).
std::vector<float> linspace_f32(float start, float end, int steps);

// The 4 table rows and fp32 weights that make one token's position embedding: the
// align-corners bilinear sample of the side x side table at linspace(0, side - 1, h) x
// linspace(0, side - 1, w), corners in the order (floor, floor), (floor, ceil),
// (ceil, floor), (ceil, ceil). Token order as vision_patch_coords.
struct PosTaps {
    std::array<int, 4> row{};
    std::array<float, 4> weight{};
};
std::vector<PosTaps> vision_pos_taps(const GridThw& g, int side, int merge);

// Rotary on one head vector of head_dim: angles row * inv_freq (head_dim / 4 of them) then
// col * inv_freq, that half repeated twice, applied with rotate_half. inv_freq is
// 1 / theta^(2i / (head_dim / 2)), i < head_dim / 4 (rope_inv_freq(head_dim / 2, theta)).
void vision_rope(float* head, int head_dim, int row, int col, const std::vector<float>& inv_freq);

}  // namespace cadmate::model
