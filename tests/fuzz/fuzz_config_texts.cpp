// libFuzzer target for the small text inputs beside the data: the first byte % 3 picks a
// dataset's manifest.jsonl (parse_manifest), a reward config (parse_reward_config: the
// `--config` file of reward/eval/serve) or a Qwen3 config.json (parse_qwen3_config). Each
// either refuses with its error type naming the file or returns what its header promises;
// anything else (a crash, a sanitizer report, a broken promise) is a bug.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "data/errors.hpp"
#include "data/manifest.hpp"
#include "model/checkpoint/qwen3_config.hpp"
#include "model/common/model_error.hpp"
#include "score/reward_config.hpp"

namespace {

using namespace cadmate;

void fuzz_manifest(const std::string& text) {
    std::map<std::string, std::string> failed;
    const auto entries = detail::parse_manifest(text, "manifest.jsonl", failed);
    size_t lines = 1;
    for (char ch : text) lines += ch == '\n';
    std::set<std::string> ids;
    for (const auto& e : entries) {
        if (e.id.empty() || e.line < 1 || e.line > lines) std::abort();
        if (!ids.insert(e.id).second) std::abort();  // a duplicate id was kept
    }
    if (entries.size() + failed.size() > lines) std::abort();
}

void fuzz_reward_config(const std::string& text) {
    RewardConfig c;
    try {
        c = parse_reward_config(text, "reward.json");
    } catch (const DataError& e) {
        if (e.file() != "reward.json") std::abort();
        return;
    }
    for (double w : {c.w_spatial, c.w_collision, c.w_format, c.pass_dt, c.pass_dr, c.advantage_eps})
        if (!std::isfinite(w) || w < 0) std::abort();
    if (!std::isfinite(c.tau_t) || !std::isfinite(c.tau_r) || c.tau_t <= 0 || c.tau_r <= 0) std::abort();
}

void fuzz_qwen3_config(const std::string& text) {
    model::Qwen3Config c;
    try {
        c = model::parse_qwen3_config(text, "config.json");
    } catch (const model::ModelError& e) {
        if (std::string(e.what()).rfind("config.json", 0) != 0) std::abort();
        return;
    }
    for (int v : {c.hidden_size, c.intermediate_size, c.num_hidden_layers, c.num_attention_heads,
                  c.num_key_value_heads, c.head_dim, c.vocab_size, c.max_position_embeddings})
        if (v <= 0) std::abort();
    if (c.head_dim % 2 != 0 || c.num_attention_heads % c.num_key_value_heads != 0) std::abort();
    if (!(c.rms_norm_eps > 0) || !(c.rope_theta > 0)) std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    if (size == 0) return 0;
    const std::string text(reinterpret_cast<const char*>(data) + 1, size - 1);
    switch (data[0] % 3) {
        case 0: fuzz_manifest(text); break;
        case 1: fuzz_reward_config(text); break;
        default: fuzz_qwen3_config(text); break;
    }
    return 0;
}
