#include "model/vision/vision_config.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <set>

#include "model/checkpoint/read_text.hpp"
#include "model/common/model_error.hpp"

namespace cadmate::model {

namespace {

// Sizes are bounded so products such as patch_dim and hidden * merge^2 stay far from int
// overflow; real Qwen3-VL values are a few thousand at most.
constexpr long long kMaxSize = 1 << 20;

int get_int(const nlohmann::json& j, const char* key, const std::string& where, int def) {
    if (!j.contains(key) || j[key].is_null()) return def;
    const auto& v = j[key];
    if (!v.is_number_integer() || v.get<long long>() <= 0 || v.get<long long>() > kMaxSize)
        throw ModelError(where + key + "' must be a positive integer (at most " + std::to_string(kMaxSize) + ")");
    return static_cast<int>(v.get<long long>());
}

long long get_pixels(const nlohmann::json& j, const char* key, const std::string& where, long long def) {
    if (!j.contains(key) || j[key].is_null()) return def;
    const auto& v = j[key];
    if (!v.is_number_integer() || v.get<long long>() <= 0 || v.get<long long>() > (1ll << 40))
        throw ModelError(where + key + "' must be a positive integer pixel count");
    return v.get<long long>();
}

double get_positive(const nlohmann::json& j, const char* key, const std::string& where, double def) {
    if (!j.contains(key) || j[key].is_null()) return def;
    if (!j[key].is_number() || !(j[key].get<double>() > 0) || !std::isfinite(j[key].get<double>()))
        throw ModelError(where + key + "' must be a positive number");
    return j[key].get<double>();
}

bool get_bool(const nlohmann::json& j, const char* key, const std::string& where, bool def) {
    if (!j.contains(key) || j[key].is_null()) return def;
    if (!j[key].is_boolean()) throw ModelError(where + key + "' must be a boolean");
    return j[key].get<bool>();
}

std::array<double, 3> get_triple(const nlohmann::json& j, const char* key, const std::string& where,
                                 std::array<double, 3> def, bool positive) {
    if (!j.contains(key) || j[key].is_null()) return def;
    const auto& v = j[key];
    std::array<double, 3> out{};
    if (v.is_number()) {  // transformers accepts one value for every channel
        out.fill(v.get<double>());
    } else if (v.is_array() && v.size() == 3) {
        for (int c = 0; c < 3; ++c) {
            if (!v[c].is_number()) throw ModelError(where + key + "' must hold 3 numbers");
            out[static_cast<std::size_t>(c)] = v[c].get<double>();
        }
    } else {
        throw ModelError(where + key + "' must be a number or a list of 3 numbers");
    }
    for (double x : out)
        if (!std::isfinite(x) || (positive && !(x > 0)))
            throw ModelError(where + key + "' must hold finite" + (positive ? " positive" : "") + " numbers");
    return out;
}

}  // namespace

int Qwen3VLVisionConfig::grid_per_side() const {
    return static_cast<int>(std::lround(std::sqrt(static_cast<double>(num_position_embeddings))));
}

Qwen3VLVisionConfig parse_vision_config(const nlohmann::json& j, const std::string& label) {
    if (!j.is_object()) throw ModelError(label + ": vision_config must be an object");
    const std::string where = label + ": vision_config.'";
    Qwen3VLVisionConfig c;
    c.depth = get_int(j, "depth", where, c.depth);
    c.hidden_size = get_int(j, "hidden_size", where, c.hidden_size);
    c.intermediate_size = get_int(j, "intermediate_size", where, c.intermediate_size);
    c.num_heads = get_int(j, "num_heads", where, c.num_heads);
    c.in_channels = get_int(j, "in_channels", where, c.in_channels);
    c.patch_size = get_int(j, "patch_size", where, c.patch_size);
    c.temporal_patch_size = get_int(j, "temporal_patch_size", where, c.temporal_patch_size);
    c.spatial_merge_size = get_int(j, "spatial_merge_size", where, c.spatial_merge_size);
    c.out_hidden_size = get_int(j, "out_hidden_size", where, c.out_hidden_size);
    c.num_position_embeddings = get_int(j, "num_position_embeddings", where, c.num_position_embeddings);
    if (j.contains("hidden_act") && !j["hidden_act"].is_null()) {
        if (!j["hidden_act"].is_string()) throw ModelError(where + "hidden_act' must be a string");
        c.hidden_act = j["hidden_act"].get<std::string>();
    }
    if (c.hidden_act != "gelu_pytorch_tanh")
        throw ModelError(where + "hidden_act' is '" + c.hidden_act +
                         "': only gelu_pytorch_tanh (Qwen3-VL's) is supported");
    if (j.contains("deepstack_visual_indexes") && !j["deepstack_visual_indexes"].is_null()) {
        const auto& d = j["deepstack_visual_indexes"];
        if (!d.is_array()) throw ModelError(where + "deepstack_visual_indexes' must be a list of layer indexes");
        c.deepstack_visual_indexes.clear();
        for (const auto& x : d) {
            if (!x.is_number_integer()) throw ModelError(where + "deepstack_visual_indexes' must hold integers");
            c.deepstack_visual_indexes.push_back(static_cast<int>(x.get<long long>()));
        }
    }
    // The rotary base: transformers >= 5 may write rope_parameters {rope_type: axial, rope_theta}.
    c.rope_theta = get_positive(j, "rope_theta", where, c.rope_theta);
    if (j.contains("rope_parameters") && !j["rope_parameters"].is_null()) {
        const auto& rp = j["rope_parameters"];
        if (!rp.is_object()) throw ModelError(where + "rope_parameters' must be an object");
        const std::string w2 = label + ": vision_config.rope_parameters.'";
        c.rope_theta = get_positive(rp, "rope_theta", w2, c.rope_theta);
        if (rp.contains("rope_type") && rp["rope_type"] != "axial" && rp["rope_type"] != "default")
            throw ModelError(w2 + "rope_type' " + rp["rope_type"].dump() + " is not supported (want axial)");
    }

    if (c.hidden_size % c.num_heads != 0)
        throw ModelError(where + "hidden_size' " + std::to_string(c.hidden_size) + " is not a multiple of num_heads " +
                         std::to_string(c.num_heads));
    if (c.head_dim() % 4 != 0)
        throw ModelError(where + "hidden_size' / num_heads = " + std::to_string(c.head_dim()) +
                         " must be a multiple of 4 (2-D rotary over rows and columns)");
    const int side = c.grid_per_side();
    if (static_cast<long long>(side) * side != c.num_position_embeddings)
        throw ModelError(where + "num_position_embeddings' " + std::to_string(c.num_position_embeddings) +
                         " is not a square (the learned position grid)");
    if (static_cast<long long>(c.patch_dim()) > kMaxSize * 16 ||
        static_cast<long long>(c.hidden_size) * c.merge_unit() > kMaxSize)
        throw ModelError(label + ": vision_config patch or merged sizes are too large");
    std::set<int> seen;
    for (int d : c.deepstack_visual_indexes) {
        if (d < 0 || d >= c.depth)
            throw ModelError(where + "deepstack_visual_indexes' holds " + std::to_string(d) + ", outside [0, depth " +
                             std::to_string(c.depth) + ")");
        if (!seen.insert(d).second)
            throw ModelError(where + "deepstack_visual_indexes' lists layer " + std::to_string(d) + " twice");
    }
    return c;
}

ImageProcessorConfig parse_image_processor_config(const std::string& text, const std::string& label) {
    const nlohmann::json j = nlohmann::json::parse(text, nullptr, false);
    if (j.is_discarded() || !j.is_object()) throw ModelError(label + ": not a JSON object");
    const std::string where = label + ": '";
    ImageProcessorConfig c;
    c.patch_size = get_int(j, "patch_size", where, c.patch_size);
    c.temporal_patch_size = get_int(j, "temporal_patch_size", where, c.temporal_patch_size);
    c.merge_size = get_int(j, "merge_size", where, c.merge_size);
    if (j.contains("size") && !j["size"].is_null()) {
        const auto& s = j["size"];
        if (!s.is_object()) throw ModelError(where + "size' must be an object");
        const std::string w2 = label + ": size.'";
        c.min_pixels = get_pixels(s, "shortest_edge", w2, c.min_pixels);
        c.max_pixels = get_pixels(s, "longest_edge", w2, c.max_pixels);
        c.min_pixels = get_pixels(s, "min_pixels", w2, c.min_pixels);
        c.max_pixels = get_pixels(s, "max_pixels", w2, c.max_pixels);
    }
    c.min_pixels = get_pixels(j, "min_pixels", where, c.min_pixels);
    c.max_pixels = get_pixels(j, "max_pixels", where, c.max_pixels);
    if (c.min_pixels > c.max_pixels)
        throw ModelError(label + ": min pixels " + std::to_string(c.min_pixels) + " exceed max pixels " +
                         std::to_string(c.max_pixels));
    c.image_mean = get_triple(j, "image_mean", where, c.image_mean, false);
    c.image_std = get_triple(j, "image_std", where, c.image_std, true);
    c.rescale_factor = get_positive(j, "rescale_factor", where, c.rescale_factor);
    c.do_resize = get_bool(j, "do_resize", where, c.do_resize);
    c.do_rescale = get_bool(j, "do_rescale", where, c.do_rescale);
    c.do_normalize = get_bool(j, "do_normalize", where, c.do_normalize);
    // PILImageResampling.BICUBIC; anything else would resize differently from what we do.
    if (j.contains("resample") && !j["resample"].is_null() && j["resample"] != 3)
        throw ModelError(where + "resample' is " + j["resample"].dump() + ": only 3 (bicubic) is supported");
    return c;
}

ImageProcessorConfig load_image_processor_config(const std::string& path) {
    return parse_image_processor_config(read_text_file(path), path);
}

}  // namespace cadmate::model
