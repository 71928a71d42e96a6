// A chat input as the multi-turn rollout builds it: a list of segments, each a piece of
// text or an RGB image, and the hook that turns segments into the tokens fed to one live
// sequence. Text-only models use TextEncoder; a vision-language model (Qwen3-VL) plugs in
// its own MessageEncoder, and everything else of the rollout loop stays as it is.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "model/tokenizer/bpe_tokenizer.hpp"

namespace cadmate::model {

// 8-bit RGB, rows top to bottom, 3 bytes per pixel (the renderer's layout).
struct RgbImage {
    int width = 0, height = 0;
    std::vector<std::uint8_t> rgb;
};

// Exactly one of the two: text (image null) or an image.
struct Segment {
    std::string text;
    std::shared_ptr<const RgbImage> image;

    static Segment of_text(std::string t) { return {std::move(t), nullptr}; }
    static Segment of_image(std::shared_ptr<const RgbImage> img) { return {{}, std::move(img)}; }
    bool is_image() const { return image != nullptr; }
};
using Segments = std::vector<Segment>;

// Adjacent text segments joined (a split never changes the tokens: text is tokenized as
// one run between images); images kept in order.
Segments join_text(const Segments& segments);
// The text of segments; each image as `image_text` (e.g. "<image>" in logs and tests).
std::string segments_text(const Segments& segments, const std::string& image_text = "<image>");

// The contract with the rollout loop (host/rollout/rollout_loop.hpp):
// - encode(seq, segments) returns the token ids the loop will append to live sequence `seq`
//   of the loop's CausalLm, right after the call and before any other encode for `seq`.
// - The segments are ChatML: the loop puts the <|im_start|>/<|im_end|> framing into the
//   text segments itself, so an encoder only maps text to ids and images to whatever the
//   model reads for them.
// - An image segment: a vision-language encoder returns the image's placeholder ids
//   (Qwen3-VL: <|vision_start|> <|image_pad|> x N <|vision_end|>) and registers the pixels
//   with `seq`, so that its CausalLm::forward, when it is fed those ids of `seq` in order,
//   uses the vision embeddings in their place and the model's 3-D (MRoPE) positions. The
//   last segment of every input is text (the generation prompt), so the placeholders are
//   always fed in a prefill, never as the row whose logits start a generation.
// - The loop forks a sequence after feeding its first input (the K samples of an
//   assembly share it): fork must carry whatever per-sequence state the model keeps
//   beyond the KV cache (Qwen3-VL: the position offset the images left, rope_delta).
class MessageEncoder {
public:
    virtual ~MessageEncoder() = default;
    virtual bool accepts_images() const = 0;
    virtual std::vector<int> encode(int seq, const Segments& segments) = 0;
};

// Text only: the tokenizer's ids of the joined text; an image segment is a ModelError.
class TextEncoder final : public MessageEncoder {
public:
    explicit TextEncoder(const BpeTokenizer& tokenizer) : tok_(tokenizer) {}
    bool accepts_images() const override { return false; }
    std::vector<int> encode(int seq, const Segments& segments) override;

private:
    const BpeTokenizer& tok_;
};

}  // namespace cadmate::model
