// Qwen3VLForConditionalGeneration's language side on the CPU (fp32): the Qwen3 decoder of
// model/qwen3/qwen3_cpu with interleaved MRoPE, image rows fed with the vision encoder's
// embeddings, and DeepStack (the encoder's intermediate features added to the image rows
// after the first decoder layers), as transformers' Qwen3VLModel / Qwen3VLTextModel.
//
// Prefilling a prompt with images:
//   1. Run the vision encoder on each image (model/vision/vision_encoder_cpu.hpp) and keep,
//      per image, its grid_thw, merged embeddings [tokens][hidden] and DeepStack features
//      [k][tokens][hidden] as an ImageFeatures.
//   2. Build the ids: the text with one image placeholder per image (the image token, bare or
//      between vision_start / vision_end), then expand_prompt(ids, grids) (or
//      expand_image_placeholders): each image becomes N = t*h*w/merge^2 image tokens.
//   3. Either call prefill(seq, ids, images) and decode(...) here, or wrap the model in a
//      Qwen3VLCpuLm (model/vl/qwen3vl_lm.hpp, the CausalLm) and queue the images there.
#pragma once

#include <functional>
#include <map>
#include <span>
#include <string>
#include <vector>

#include "model/checkpoint/qwen3vl_config.hpp"
#include "model/qwen3/qwen3_cpu.hpp"
#include "model/vision/vision_encoder_cpu.hpp"
#include "model/vl/mrope_positions.hpp"

namespace cadmate::model {

class Checkpoint;

// Where a Qwen3-VL checkpoint keeps its text decoder: "model.language_model." (transformers)
// or "model." (checkpoints from before the Qwen2-VL refactor).
std::string qwen3vl_text_prefix(const Checkpoint& ckpt);
// The text tensors of a Qwen3-VL checkpoint directory (under that prefix, and lm_head.weight)
// with the config's text shapes.
Qwen3Weights load_qwen3vl_text_weights(const std::string& dir, const Qwen3VLConfig& c);

// One image's vision-encoder output.
struct ImageFeatures {
    GridThw grid;
    std::vector<float> embeds;                  // [tokens][text hidden]
    std::vector<std::vector<float>> deepstack;  // [k][tokens][text hidden], k <= decoder layers
};

// The vision encoder's output for several images (concatenated in grid order) split into
// one ImageFeatures per image. ModelError when its token counts do not match the grids.
std::vector<ImageFeatures> split_vision_output(const VisionOutput& out, std::span<const GridThw> grids, int merge);

struct VlRowPlan;

// Runs a plan's rows (vl_row_plan.hpp) on the CPU decoder, a row on the KV cache
// cache_of(row.seq), with the plan's DeepStack features; logits [out_rows.size()][vocab] of
// the listed rows. Qwen3VLCpu and the CausalLm's CPU backend (qwen3vl_lm.hpp) both run this.
std::vector<float> forward_vl_rows(const Qwen3Cpu& text, const VlRowPlan& plan, std::span<const int> out_rows,
                                   const std::function<KVCache&(int)>& cache_of);

// A sequence: its KV cache and the rope delta its prompt's images left (0 for text only).
struct VlSequence {
    KVCache cache;
    int rope_delta = 0;
};

class Qwen3VLCpu {
public:
    Qwen3VLCpu(Qwen3VLConfig config, Qwen3Weights text);
    // config.json + the text tensors of a Qwen3-VL checkpoint directory: model.language_model.*
    // (or the older model.* layout) and lm_head.weight (absent or tied: the embedding).
    explicit Qwen3VLCpu(const std::string& dir);

    const Qwen3VLConfig& config() const { return config_; }
    const Qwen3Cpu& text() const { return text_; }
    VisionTokenIds vision_tokens() const;
    VlSequence new_sequence() const { return {text_.new_cache(), 0}; }
    std::vector<int> expand_prompt(std::span<const int> ids, std::span<const GridThw> grids) const {
        return expand_image_placeholders(ids, grids, vision_tokens());
    }

    // Ids appended to one sequence. With images, the ids' image runs take them in order
    // (positions by mrope_positions, offset by the sequence's next text position) and the
    // sequence's rope_delta grows by the chunk's; without, every id is text (an image token
    // too, as transformers treats one when no image is given).
    struct Chunk {
        VlSequence* seq = nullptr;
        std::span<const int> ids;
        std::vector<const ImageFeatures*> images;
    };
    // Every chunk in one forward (a sequence's chunks in order); logits
    // [out_rows.size()][vocab] of the listed rows, a row being an index into the chunks' ids
    // concatenated. Nothing changes when it throws.
    std::vector<float> forward(std::span<const Chunk> chunks, std::span<const int> out_rows) const;
    // Logits of the last id, or of every id when all_logits.
    std::vector<float> prefill(VlSequence& seq, std::span<const int> ids, std::span<const ImageFeatures> images,
                               bool all_logits = false) const;
    // One text token for each of several distinct sequences; logits [B][vocab].
    std::vector<float> decode(std::span<VlSequence* const> seqs, std::span<const int> tokens) const;

    // The same with the config already parsed.
    Qwen3VLCpu(const std::string& dir, Qwen3VLConfig config);

private:
    Qwen3VLConfig config_;  // before text_: the loader reads it
    Qwen3Cpu text_;
};

}  // namespace cadmate::model
