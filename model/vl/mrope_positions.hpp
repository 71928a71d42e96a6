// Where the images of a Qwen3-VL prompt sit: ONE implementation for building the prompt
// ids and for the 3-D rope positions, so the number of image tokens per image can never
// disagree between the two.
//
// An image in the ids is vision_start, image_token_count(grid) image tokens, vision_end.
// Positions follow transformers' Qwen3VLModel.get_rope_index (images only): a text token
// takes (p, p, p) and the next text position is p + 1; an image's tokens, in row-major
// (t, h', w') order over its merged grid (t, h / merge, w / merge), take
// (p + t, p + h', p + w') where p is the next text position, and the text after the image
// continues from the largest of those + 1. rope_delta = (largest position + 1) - length, so
// a later token in slot s (decode) has position s + rope_delta on all three axes.
#pragma once

#include <array>
#include <span>
#include <vector>

#include "model/vision/vision_config.hpp"

namespace cadmate::model {

struct VisionTokenIds {
    int image = 0, video = 0, vision_start = 0, vision_end = 0;
    int merge = 2;  // vision_config.spatial_merge_size
};

// t * h * w / merge^2: the language-model tokens one image's grid becomes. ModelError
// unless t, h, w are positive and h, w multiples of merge.
int image_token_count(const GridThw& grid, int merge);

// A prompt with one placeholder per image -> the model's ids. A placeholder is one image
// token, either bare (it becomes vision_start + N image tokens + vision_end) or already
// between vision_start and vision_end as Qwen3-VL's chat template writes it (only the image
// token is repeated). grids[k] is the k-th placeholder's grid. ModelError on more
// placeholders than grids or fewer, a placeholder half inside vision_start/vision_end,
// consecutive image tokens (an expanded prompt), or a video token.
std::vector<int> expand_image_placeholders(std::span<const int> ids, std::span<const GridThw> grids,
                                           const VisionTokenIds& tok);

struct MropePositions {
    std::array<std::vector<int>, 3> pos;  // [t|h|w][row]
    int rope_delta = 0;
    std::vector<int> image_rows;   // every image-token row, in order (image 0's first)
    std::vector<int> image_first;  // image k's first row
};

// Positions of an expanded prompt (see above). ModelError (naming the row and image) when an
// image's run of image tokens is not exactly image_token_count(grids[k]) long, is not
// preceded by vision_start or followed by vision_end, when the ids hold more images than
// grids or fewer, on a video token, or on an empty prompt.
MropePositions mrope_positions(std::span<const int> ids, std::span<const GridThw> grids, const VisionTokenIds& tok);

}  // namespace cadmate::model
