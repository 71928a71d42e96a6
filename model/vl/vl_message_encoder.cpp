#include "model/vl/vl_message_encoder.hpp"

#include <algorithm>

#include "model/common/model_error.hpp"
#include "model/vision/image_preprocess.hpp"

namespace cadmate::model {

namespace {

// At most this many images' features are kept for reuse (a Qwen3-VL-8B image of 448^2 is
// ~13 MB of embeddings and DeepStack features).
constexpr std::size_t kCachedImages = 16;

}  // namespace

VisionTokenIds checked_vision_tokens(const BpeTokenizer& tokenizer, const Qwen3VLConfig& config,
                                     const std::string& label) {
    const auto check = [&](const char* name, int want, const char* field, bool required) {
        const std::optional<int> id = tokenizer.token_id(name);
        if (!id) {
            if (!required) return;
            throw ModelError(label + ": has no " + name + " token (config.json's " + field + " is " +
                             std::to_string(want) + ")");
        }
        if (*id != want)
            throw ModelError(label + ": " + name + " is id " + std::to_string(*id) + " but config.json's " + field +
                             " is " + std::to_string(want));
    };
    check("<|image_pad|>", config.image_token_id, "image_token_id", true);
    check("<|vision_start|>", config.vision_start_token_id, "vision_start_token_id", true);
    check("<|vision_end|>", config.vision_end_token_id, "vision_end_token_id", true);
    check("<|video_pad|>", config.video_token_id, "video_token_id", false);
    return {config.image_token_id, config.video_token_id, config.vision_start_token_id, config.vision_end_token_id,
            config.vision.spatial_merge_size};
}

Qwen3VLMessageEncoder::Qwen3VLMessageEncoder(const BpeTokenizer& tokenizer, const Qwen3VLConfig& config,
                                             VisionEncoder& vision, const ImageProcessorConfig& preprocessor,
                                             ImageFeatureQueue& lm, const std::string& tokenizer_label)
    : tokenizer_(tokenizer), vision_(vision), pre_(preprocessor), lm_(lm),
      tok_(checked_vision_tokens(tokenizer, config, tokenizer_label)) {
    const Qwen3VLVisionConfig& v = vision.vision_config();
    const auto same = [](const char* what, int pre, const char* field, int enc) {
        if (pre != enc)
            throw ModelError(std::string("preprocessor_config.json: ") + what + " " + std::to_string(pre) +
                             " but config.json's vision_config." + field + " is " + std::to_string(enc));
    };
    same("patch_size", pre_.patch_size, "patch_size", v.patch_size);
    same("merge_size", pre_.merge_size, "spatial_merge_size", v.spatial_merge_size);
    same("temporal_patch_size", pre_.temporal_patch_size, "temporal_patch_size", v.temporal_patch_size);
}

std::shared_ptr<const ImageFeatures> Qwen3VLMessageEncoder::features(const std::shared_ptr<const RgbImage>& image) {
    if (const auto it = cache_.find(image.get()); it != cache_.end()) return it->second.second;
    const PixelValues pv = preprocess_image({image->width, image->height, image->rgb}, pre_);
    const VisionOutput out = vision_.encode(pv.data, pv.grids);
    ++runs_;
    std::vector<ImageFeatures> split = split_vision_output(out, pv.grids, tok_.merge);
    auto f = std::make_shared<const ImageFeatures>(std::move(split.at(0)));
    if (cache_.size() >= kCachedImages) cache_.clear();
    cache_.emplace(image.get(), std::make_pair(image, f));
    return f;
}

std::vector<int> Qwen3VLMessageEncoder::encode(int seq, const Segments& segments) {
    std::vector<int> ids;
    std::vector<std::shared_ptr<const ImageFeatures>> images;
    const Segments joined = join_text(segments);  // text between two images is one run
    for (std::size_t s = 0; s < joined.size(); ++s) {
        const Segment& seg = joined[s];
        if (seg.is_image()) {
            const std::string what = "sequence " + std::to_string(seq) + ": image " + std::to_string(images.size());
            try {
                images.push_back(features(seg.image));
            } catch (const ModelError& e) {
                throw ModelError(what + ": " + e.what());
            }
            const int n = image_token_count(images.back()->grid, tok_.merge);
            ids.push_back(tok_.vision_start);
            ids.insert(ids.end(), static_cast<std::size_t>(n), tok_.image);
            ids.push_back(tok_.vision_end);
            continue;
        }
        const std::vector<int> text = tokenizer_.encode(seg.text);
        for (const int id : text)
            if (id == tok_.image || id == tok_.video || id == tok_.vision_start || id == tok_.vision_end)
                throw ModelError("sequence " + std::to_string(seq) + ": text segment " + std::to_string(s) +
                                 " holds the vision token " + std::to_string(id) + " (" +
                                 tokenizer_.id_token(id).value_or("?") + "): images go in image segments");
        ids.insert(ids.end(), text.begin(), text.end());
    }
    if (!images.empty()) lm_.queue_images(seq, std::move(images));
    return ids;
}

}  // namespace cadmate::model
