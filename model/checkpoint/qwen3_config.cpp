#include "model/checkpoint/qwen3_config.hpp"

#include <nlohmann/json.hpp>

#include "model/checkpoint/read_text.hpp"
#include "model/common/model_error.hpp"

namespace cadmate::model {

namespace {

int get_int(const nlohmann::json& j, const char* key, const std::string& label, bool required, int def) {
    if (!j.contains(key) || j[key].is_null()) {
        if (required) throw ModelError(label + ": missing '" + key + "'");
        return def;
    }
    const auto& v = j[key];
    if (!v.is_number_integer() || v.get<long long>() <= 0 || v.get<long long>() > (1ll << 30))
        throw ModelError(label + ": '" + key + "' must be a positive integer");
    return static_cast<int>(v.get<long long>());
}

double get_num(const nlohmann::json& j, const char* key, const std::string& label, double def) {
    if (!j.contains(key) || j[key].is_null()) return def;
    if (!j[key].is_number() || !(j[key].get<double>() > 0))
        throw ModelError(label + ": '" + key + "' must be a positive number");
    return j[key].get<double>();
}

}  // namespace

Qwen3Config parse_qwen3_config(const std::string& text, const std::string& label) {
    const nlohmann::json j = nlohmann::json::parse(text, nullptr, false);
    if (j.is_discarded() || !j.is_object()) throw ModelError(label + ": not a JSON object");
    return parse_qwen3_config_object(j, label, Qwen3ConfigRules{});
}

Qwen3Config parse_qwen3_config_object(const nlohmann::json& j, const std::string& label, const Qwen3ConfigRules& rules) {
    if (!j.is_object()) throw ModelError(label + ": not a JSON object");
    Qwen3Config c;
    if (j.contains("architectures") && j["architectures"].is_array() && !j["architectures"].empty() &&
        j["architectures"][0].is_string())
        c.architecture = j["architectures"][0].get<std::string>();
    if (j.contains("model_type") && j["model_type"].is_string() && j["model_type"] != rules.model_type)
        throw ModelError(label + ": model_type '" + j["model_type"].get<std::string>() +
                         "' is not supported (want " + rules.model_type + ")");
    c.hidden_size = get_int(j, "hidden_size", label, true, 0);
    c.intermediate_size = get_int(j, "intermediate_size", label, true, 0);
    c.num_hidden_layers = get_int(j, "num_hidden_layers", label, true, 0);
    c.num_attention_heads = get_int(j, "num_attention_heads", label, true, 0);
    c.num_key_value_heads = get_int(j, "num_key_value_heads", label, false, c.num_attention_heads);
    // Qwen3Config: head_dim defaults to hidden_size / num_attention_heads when absent
    // (Qwen3VLTextConfig: 128).
    c.head_dim = get_int(j, "head_dim", label, false,
                         rules.default_head_dim > 0 ? rules.default_head_dim : c.hidden_size / c.num_attention_heads);
    c.vocab_size = get_int(j, "vocab_size", label, true, 0);
    c.max_position_embeddings =
        get_int(j, "max_position_embeddings", label, false, rules.default_max_position_embeddings);
    c.rms_norm_eps = get_num(j, "rms_norm_eps", label, 1e-6);
    c.rope_theta = get_num(j, "rope_theta", label, rules.default_rope_theta);
    if (j.contains("tie_word_embeddings")) {
        if (!j["tie_word_embeddings"].is_boolean()) throw ModelError(label + ": 'tie_word_embeddings' must be a boolean");
        c.tie_word_embeddings = j["tie_word_embeddings"].get<bool>();
    }
    if (j.contains("rope_scaling") && !j["rope_scaling"].is_null()) {
        const auto& rs = j["rope_scaling"];
        const std::string type = rs.is_object() && rs.contains("rope_type") && rs["rope_type"].is_string()
                                     ? rs["rope_type"].get<std::string>()
                                     : (rs.is_object() && rs.contains("type") && rs["type"].is_string()
                                            ? rs["type"].get<std::string>()
                                            : std::string("?"));
        if (type != "default") throw ModelError(label + ": rope_scaling type '" + type + "' is not supported");
    }
    // transformers >= 5 writes {"rope_parameters": {"rope_theta", "rope_type"}} instead.
    if (j.contains("rope_parameters") && !j["rope_parameters"].is_null()) {
        const auto& rp = j["rope_parameters"];
        if (!rp.is_object()) throw ModelError(label + ": 'rope_parameters' must be an object");
        c.rope_theta = get_num(rp, "rope_theta", label, c.rope_theta);
        if (rp.contains("rope_type") && rp["rope_type"] != "default")
            throw ModelError(label + ": rope_parameters.rope_type '" + rp["rope_type"].dump() + "' is not supported");
    }
    if (j.contains("hidden_act") && j["hidden_act"] != "silu")
        throw ModelError(label + ": hidden_act must be 'silu'");
    // (The default hidden_size / num_attention_heads is 0 when there are more heads than units.)
    if (c.head_dim <= 0) throw ModelError(label + ": head_dim must be positive (give it, or hidden_size >= num_attention_heads)");
    if (c.head_dim % 2 != 0) throw ModelError(label + ": head_dim must be even (RoPE)");
    if (c.num_attention_heads % c.num_key_value_heads != 0)
        throw ModelError(label + ": num_attention_heads must be a multiple of num_key_value_heads");
    if (j.contains("eos_token_id")) {
        const auto& e = j["eos_token_id"];
        if (e.is_number_integer()) c.eos_token_ids.push_back(e.get<int>());
        else if (e.is_array())
            for (const auto& x : e)
                if (x.is_number_integer()) c.eos_token_ids.push_back(x.get<int>());
    }
    return c;
}

Qwen3Config load_qwen3_config(const std::string& path) { return parse_qwen3_config(read_text_file(path), path); }

}  // namespace cadmate::model
