// libFuzzer target for the Qwen3-VL configs (issue 11): an even first byte makes the rest a
// config.json for parse_qwen3vl_config, an odd one a preprocessor_config.json for
// parse_image_processor_config, whose result then sizes and patches small images. A
// ModelError is the expected answer to bad input; anything else (a crash, a sanitizer
// report, a parsed config breaking what its header promises) is a bug.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <vector>

#include "model/checkpoint/qwen3vl_config.hpp"
#include "model/common/model_error.hpp"
#include "model/vision/image_preprocess.hpp"

namespace {

using namespace cadmate::model;

void check_config(const Qwen3VLConfig& c) {
    const auto& t = c.text;
    if (t.mrope_section.size() != 3) std::abort();
    int sum = 0;
    for (int s : t.mrope_section) {
        if (s < 0) std::abort();
        sum += s;
    }
    if (2 * sum != t.head_dim) std::abort();
    const int ids[4] = {c.image_token_id, c.video_token_id, c.vision_start_token_id, c.vision_end_token_id};
    for (int i = 0; i < 4; ++i) {
        if (ids[i] < 0 || ids[i] >= t.vocab_size) std::abort();
        for (int j = 0; j < i; ++j)
            if (ids[i] == ids[j]) std::abort();
    }
    const auto& v = c.vision;
    if (v.num_heads <= 0 || v.hidden_size % v.num_heads != 0 || v.head_dim() % 4 != 0) std::abort();
    for (int d : v.deepstack_visual_indexes)
        if (d < 0 || d >= v.depth) std::abort();
    const int g = v.grid_per_side();
    if (g * g != v.num_position_embeddings) std::abort();
}

void check_processor(const ImageProcessorConfig& cfg) {
    const int f = cfg.factor();
    const int sizes[4][2] = {{64, 64}, {50, 70}, {3, 500}, {1, 1}};
    for (const auto& hw : sizes) {
        try {
            const auto r = smart_resize(hw[0], hw[1], f, cfg.min_pixels, cfg.max_pixels);
            if (f <= 0 || r[0] <= 0 || r[1] <= 0 || r[0] % f != 0 || r[1] % f != 0) std::abort();
            // Patch small results only: a hostile min_pixels may ask for a giant image, which
            // is a legitimate (if silly) request, not something to allocate in a fuzzer.
            if (static_cast<long long>(r[0]) * r[1] > (1 << 16)) continue;
            std::vector<std::uint8_t> rgb(static_cast<std::size_t>(hw[0]) * hw[1] * 3, 128);
            const PixelValues pv = preprocess_image({hw[1], hw[0], rgb}, cfg);
            if (pv.grids.size() != 1 || pv.rows() * pv.row_len != static_cast<long long>(pv.data.size())) std::abort();
            if (pv.grids[0].h * cfg.patch_size != r[0] || pv.grids[0].w * cfg.patch_size != r[1]) std::abort();
        } catch (const ModelError&) {
        }
    }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    if (size < 1) return 0;
    const std::string rest(reinterpret_cast<const char*>(data) + 1, size - 1);
    try {
        if (data[0] % 2 == 0) check_config(parse_qwen3vl_config(rest, "fuzz/config.json"));
        else check_processor(parse_image_processor_config(rest, "fuzz/preprocessor_config.json"));
    } catch (const ModelError&) {
    }
    return 0;
}
