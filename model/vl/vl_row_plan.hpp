// The rows one forward of Qwen3-VL's language side runs, planned apart from any decoder:
// each id of each chunk becomes a row with its KV slot, its MRoPE position (t, h, w) and,
// for an image run's tokens, the vision embedding it takes instead of the token's and the
// DeepStack features added to it after the first layers. The CPU decoder (Qwen3VLCpu) and
// the generic CausalLm (qwen3vl_lm.hpp, over the CPU or the CUDA decoder) run the same plan,
// so positions can never differ between devices.
#pragma once

#include <array>
#include <map>
#include <span>
#include <vector>

#include "model/checkpoint/qwen3vl_config.hpp"
#include "model/vl/mrope_positions.hpp"

namespace cadmate::model {

struct ImageFeatures;

// Ids appended to a sequence (named by any int the caller chooses). With images, the ids'
// image runs take them in order (positions by mrope_positions, offset by the sequence's next
// text position) and the sequence's rope delta grows by the chunk's; without, every id is
// text (an image token too, as transformers treats one when no image is given).
struct VlPlanChunk {
    int seq = 0;
    std::span<const int> ids;
    std::vector<const ImageFeatures*> images;
};

struct VlSeqState {
    int length = 0;      // tokens in the KV cache
    int rope_delta = 0;  // text position = length + rope_delta
};

struct VlRowPlan {
    struct Row {
        int seq = 0;
        int slot = 0;  // the sequence's KV slot: its rows take slots length, length + 1, ... in order
        std::array<int, 3> pos{};
        int token = 0;
        const float* embed = nullptr;  // [hidden] of an ImageFeatures, or null: the token's embedding
    };
    std::vector<Row> rows;
    std::vector<int> deepstack_rows;  // the image rows, increasing
    int deepstack_levels = 0;
    std::vector<float> deepstack;  // [levels][deepstack_rows][hidden]
    std::map<int, VlSeqState> after;  // each sequence's state once the rows ran
};

// The special token ids and merge size of a Qwen3-VL config.
VisionTokenIds vision_token_ids(const Qwen3VLConfig& c);

// `before` holds the state of every sequence the chunks name (a ModelError otherwise); a
// sequence's chunks are taken in order. ModelError for an empty chunk, a null image, image
// features whose sizes do not match their grid and hidden size, or images with different
// numbers of DeepStack levels.
VlRowPlan plan_vl_rows(std::span<const VlPlanChunk> chunks, const std::map<int, VlSeqState>& before,
                       const VisionTokenIds& tok, int hidden);

}  // namespace cadmate::model
