#include "model/checkpoint/qwen3vl_config.hpp"

#include <nlohmann/json.hpp>

#include "model/checkpoint/read_text.hpp"
#include "model/common/model_error.hpp"

namespace cadmate::model {

namespace {

int token_id(const nlohmann::json& j, const char* key, const std::string& label, int def, int vocab) {
    if (!j.contains(key) || j[key].is_null()) {
        // transformers' default is Qwen3-VL's own id: outside a smaller vocab it would index
        // past the embedding table, so it is held to the same range (found by fuzz_vl_config).
        if (def >= vocab)
            throw ModelError(label + ": '" + key + "' is absent and its default " + std::to_string(def) +
                             " is outside vocab_size = " + std::to_string(vocab));
        return def;
    }
    const auto& v = j[key];
    if (!v.is_number_integer() || v.get<long long>() < 0 || v.get<long long>() >= vocab)
        throw ModelError(label + ": '" + key + "' must be a token id in [0, vocab_size = " + std::to_string(vocab) + ")");
    return static_cast<int>(v.get<long long>());
}

// The MRoPE keys of one rope object (text_config.rope_scaling or .rope_parameters).
void read_mrope(const nlohmann::json& rope, const std::string& where, const std::string& label,
                std::vector<int>* section, bool* seen_section) {
    if (!rope.is_object()) return;
    if (rope.contains("mrope_interleaved")) {
        const auto& mi = rope["mrope_interleaved"];
        if (!mi.is_boolean()) throw ModelError(label + ": " + where + ".mrope_interleaved must be a boolean");
        if (!mi.get<bool>())
            throw ModelError(label + ": " + where +
                             ".mrope_interleaved false (sectioned MRoPE, Qwen2-VL style) is not supported");
    }
    if (!rope.contains("mrope_section")) return;
    const auto& ms = rope["mrope_section"];
    std::vector<int> s;
    if (ms.is_array())
        for (const auto& x : ms) {
            if (!x.is_number_integer() || x.get<long long>() < 0 || x.get<long long>() > (1 << 20)) {
                s.clear();
                break;
            }
            s.push_back(static_cast<int>(x.get<long long>()));
        }
    if (s.size() != 3 || ms.size() != 3)
        throw ModelError(label + ": " + where + ".mrope_section must be 3 non-negative integers");
    if (*seen_section && s != *section)
        throw ModelError(label + ": text_config.rope_scaling.mrope_section and rope_parameters.mrope_section differ");
    *section = s;
    *seen_section = true;
}

}  // namespace

Qwen3VLConfig parse_qwen3vl_config(const std::string& text, const std::string& label) {
    const nlohmann::json j = nlohmann::json::parse(text, nullptr, false);
    if (j.is_discarded() || !j.is_object()) throw ModelError(label + ": not a JSON object");
    if (!j.contains("model_type") || !j["model_type"].is_string() || j["model_type"] != "qwen3_vl")
        throw ModelError(label + ": model_type " + (j.contains("model_type") ? j["model_type"].dump() : "(absent)") +
                         " is not supported (want qwen3_vl)");
    Qwen3VLConfig c;
    if (j.contains("architectures") && j["architectures"].is_array() && !j["architectures"].empty() &&
        j["architectures"][0].is_string())
        c.architecture = j["architectures"][0].get<std::string>();
    if (!j.contains("text_config") || !j["text_config"].is_object())
        throw ModelError(label + ": missing 'text_config' object");
    const nlohmann::json& tj = j["text_config"];
    const std::string tlabel = label + ": text_config";
    // Qwen3VLTextConfig's defaults: head_dim 128, rope_theta 5e6, 128000 positions.
    Qwen3ConfigRules rules;
    rules.model_type = "qwen3_vl_text";
    rules.default_head_dim = 128;
    rules.default_rope_theta = 5000000.0;
    rules.default_max_position_embeddings = 128000;
    c.text = parse_qwen3_config_object(tj, tlabel, rules);
    c.text.architecture = c.architecture;

    std::vector<int> section{24, 20, 20};  // transformers' default when the config names none
    bool seen = false;
    if (tj.contains("rope_scaling")) read_mrope(tj["rope_scaling"], "text_config.rope_scaling", label, &section, &seen);
    if (tj.contains("rope_parameters"))
        read_mrope(tj["rope_parameters"], "text_config.rope_parameters", label, &section, &seen);
    if (section[0] + section[1] + section[2] != c.text.head_dim / 2)
        throw ModelError(label + ": text_config mrope_section [" + std::to_string(section[0]) + ", " +
                         std::to_string(section[1]) + ", " + std::to_string(section[2]) + "] must sum to head_dim / 2 = " +
                         std::to_string(c.text.head_dim / 2));
    c.text.mrope_section = section;

    // Tied embeddings: transformers has read the flag from either level over its versions;
    // both are accepted, a disagreement is refused rather than guessed.
    const bool top_tie = j.contains("tie_word_embeddings");
    const bool text_tie = tj.contains("tie_word_embeddings");
    if (top_tie && !j["tie_word_embeddings"].is_boolean())
        throw ModelError(label + ": 'tie_word_embeddings' must be a boolean");
    if (top_tie && text_tie && j["tie_word_embeddings"].get<bool>() != c.text.tie_word_embeddings)
        throw ModelError(label + ": 'tie_word_embeddings' differs between the top level and text_config");
    if (top_tie && !text_tie) c.text.tie_word_embeddings = j["tie_word_embeddings"].get<bool>();

    if (c.text.eos_token_ids.empty() && j.contains("eos_token_id")) {
        const auto& e = j["eos_token_id"];
        if (e.is_number_integer()) c.text.eos_token_ids.push_back(e.get<int>());
        else if (e.is_array())
            for (const auto& x : e)
                if (x.is_number_integer()) c.text.eos_token_ids.push_back(x.get<int>());
    }

    const int V = c.text.vocab_size;
    c.image_token_id = token_id(j, "image_token_id", label, c.image_token_id, V);
    c.video_token_id = token_id(j, "video_token_id", label, c.video_token_id, V);
    c.vision_start_token_id = token_id(j, "vision_start_token_id", label, c.vision_start_token_id, V);
    c.vision_end_token_id = token_id(j, "vision_end_token_id", label, c.vision_end_token_id, V);
    const int ids[4] = {c.image_token_id, c.video_token_id, c.vision_start_token_id, c.vision_end_token_id};
    for (int a = 0; a < 4; ++a)
        for (int b = a + 1; b < 4; ++b)
            if (ids[a] == ids[b])
                throw ModelError(label + ": image/video/vision_start/vision_end token ids must differ (" +
                                 std::to_string(ids[a]) + " repeats)");

    if (!j.contains("vision_config") || !j["vision_config"].is_object())
        throw ModelError(label + ": missing 'vision_config' object");
    c.vision = parse_vision_config(j["vision_config"], label);
    if (c.vision.out_hidden_size != c.text.hidden_size)
        throw ModelError(label + ": vision_config.out_hidden_size " + std::to_string(c.vision.out_hidden_size) +
                         " must equal text_config.hidden_size " + std::to_string(c.text.hidden_size));
    if (static_cast<int>(c.vision.deepstack_visual_indexes.size()) > c.text.num_hidden_layers)
        throw ModelError(label + ": vision_config.deepstack_visual_indexes has more entries than text_config has layers");
    return c;
}

Qwen3VLConfig load_qwen3vl_config(const std::string& path) { return parse_qwen3vl_config(read_text_file(path), path); }

}  // namespace cadmate::model
