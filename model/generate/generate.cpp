#include "model/generate/generate.hpp"

#include <algorithm>

#include "model/common/model_error.hpp"

namespace cadmate::model {

std::vector<Generation> generate(const Qwen3Cpu& model, const BpeTokenizer* tokenizer, std::span<const int> prompt,
                                 int samples, const GenerateOptions& opt, std::uint64_t first_sample,
                                 std::vector<float>* prompt_logits) {
    validate(opt.sampling);
    if (samples < 1) throw ModelError("generate: samples must be >= 1");
    if (opt.max_new < 0) throw ModelError("generate: max-new must be >= 0");
    if (!opt.stop_strings.empty() && !tokenizer) throw ModelError("generate: stop strings need a tokenizer");
    const int V = model.config().vocab_size;
    KVCache base = model.new_cache();
    std::vector<float> last = model.prefill(base, prompt, prompt_logits != nullptr);
    if (prompt_logits) {
        *prompt_logits = last;
        last.assign(prompt_logits->end() - V, prompt_logits->end());
    }

    std::vector<Generation> out(static_cast<std::size_t>(samples));
    std::vector<KVCache> caches(static_cast<std::size_t>(samples), base);  // shared prefix: copied once each
    std::vector<SampleRng> rngs;
    for (int s = 0; s < samples; ++s) rngs.emplace_back(opt.seed, first_sample + static_cast<std::uint64_t>(s));
    std::vector<std::vector<float>> logits(static_cast<std::size_t>(samples), last);
    std::vector<int> active(static_cast<std::size_t>(samples));
    for (int s = 0; s < samples; ++s) active[static_cast<std::size_t>(s)] = s;
    if (opt.max_new == 0)
        for (auto& g : out) g.finish = "length";

    for (int step = 0; step < opt.max_new && !active.empty(); ++step) {
        std::vector<int> next_active, tokens;
        std::vector<KVCache*> ptrs;
        for (const int s : active) {
            Generation& g = out[static_cast<std::size_t>(s)];
            const auto& lg = logits[static_cast<std::size_t>(s)];
            if (opt.keep_logits) g.step_logits.push_back(lg);
            const SampledToken t = sample_token(lg.data(), V, opt.sampling, rngs[static_cast<std::size_t>(s)]);
            g.ids.push_back(t.token);
            g.logprobs.push_back(t.logprob);
            g.kept_mass.push_back(t.kept_mass);
            if (std::find(opt.stop_ids.begin(), opt.stop_ids.end(), t.token) != opt.stop_ids.end()) {
                g.finish = "stop_token";
                continue;
            }
            if (!opt.stop_strings.empty()) {
                const std::string text = tokenizer->decode(g.ids);
                if (std::any_of(opt.stop_strings.begin(), opt.stop_strings.end(),
                                [&](const std::string& ss) { return !ss.empty() && text.find(ss) != std::string::npos; })) {
                    g.finish = "stop_string";
                    continue;
                }
            }
            if (step + 1 == opt.max_new) {
                g.finish = "length";
                continue;
            }
            next_active.push_back(s);
            tokens.push_back(t.token);
            ptrs.push_back(&caches[static_cast<std::size_t>(s)]);
        }
        active = next_active;
        if (active.empty()) break;
        const std::vector<float> batch = model.decode(ptrs, tokens);
        for (std::size_t i = 0; i < active.size(); ++i)
            logits[static_cast<std::size_t>(active[i])].assign(batch.begin() + static_cast<std::ptrdiff_t>(i * V),
                                                               batch.begin() + static_cast<std::ptrdiff_t>((i + 1) * V));
    }
    return out;
}

}  // namespace cadmate::model
