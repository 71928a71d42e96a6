// Qwen3-VL's MessageEncoder (the contract is in model/generate/message.hpp): text segments
// through the tokenizer; each RGB image preprocessed as transformers' Qwen2VLImageProcessor
// does (preprocessor_config.json), run through the vision encoder, written into the ids as
// <|vision_start|> <|image_pad|> x N <|vision_end|> (N = image_token_count of its grid, the
// function the MRoPE positions use) and its features queued for the sequence on the
// language model, which splices them in when those ids are fed (qwen3vl_cpu.hpp).
#pragma once

#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "model/checkpoint/qwen3vl_config.hpp"
#include "model/generate/message.hpp"
#include "model/vision/vision_config.hpp"
#include "model/vision/vision_encoder.hpp"
#include "model/vl/mrope_positions.hpp"
#include "model/vl/qwen3vl_lm.hpp"

namespace cadmate::model {

// config.json's image / video / vision_start / vision_end ids, each checked against the id
// the tokenizer gives its name (<|image_pad|>, <|video_pad|>, <|vision_start|>,
// <|vision_end|>; the video token only when the tokenizer has it). ModelError naming
// `label` (the tokenizer file), the token and both ids on a mismatch or a missing token.
VisionTokenIds checked_vision_tokens(const BpeTokenizer& tokenizer, const Qwen3VLConfig& config,
                                     const std::string& label);

class Qwen3VLMessageEncoder final : public MessageEncoder {
public:
    // `tokenizer_label` names the tokenizer in errors. ModelError when the special tokens
    // disagree with config.json or the preprocessor's patch / merge / temporal sizes with the
    // vision encoder's. The references must outlive the encoder.
    Qwen3VLMessageEncoder(const BpeTokenizer& tokenizer, const Qwen3VLConfig& config, VisionEncoder& vision,
                          const ImageProcessorConfig& preprocessor, ImageFeatureQueue& lm,
                          const std::string& tokenizer_label);
    bool accepts_images() const override { return true; }
    // ModelError (nothing queued) for an image the preprocessor refuses or text that holds
    // one of the vision special tokens (images must come as image segments).
    std::vector<int> encode(int seq, const Segments& segments) override;
    const VisionTokenIds& tokens() const { return tok_; }
    // Vision-encoder runs so far (an image object seen again reuses its features).
    std::size_t encoder_runs() const { return runs_; }

private:
    std::shared_ptr<const ImageFeatures> features(const std::shared_ptr<const RgbImage>& image);

    const BpeTokenizer& tokenizer_;
    VisionEncoder& vision_;
    ImageProcessorConfig pre_;
    ImageFeatureQueue& lm_;
    VisionTokenIds tok_;
    std::size_t runs_ = 0;
    // The same image object (rollout::RenderedViews hands a repeated state's views out
    // again) is encoded once; the key's image is held so its address cannot be reused.
    std::map<const RgbImage*, std::pair<std::shared_ptr<const RgbImage>, std::shared_ptr<const ImageFeatures>>> cache_;
};

}  // namespace cadmate::model
