#include "model/generate/generate.hpp"

#include <algorithm>
#include <set>
#include <string>

#include "model/common/model_error.hpp"

namespace cadmate::model {

namespace {

void check_options(const BpeTokenizer* tokenizer, int samples, const GenerateOptions& opt) {
    validate(opt.sampling);
    if (samples < 1) throw ModelError("generate: samples must be >= 1");
    if (opt.max_new < 0) throw ModelError("generate: max-new must be >= 0");
    if (!opt.stop_strings.empty() && !tokenizer) throw ModelError("generate: stop strings need a tokenizer");
}

void check_prompt(std::span<const int> prompt, int vocab) {
    if (prompt.empty()) throw ModelError("prefill: no tokens");
    for (const int t : prompt)
        if (t < 0 || t >= vocab)
            throw ModelError("token id " + std::to_string(t) + " outside the model's vocab [0, " + std::to_string(vocab) + ")");
}

// Sequences live only for one call, whatever happens in it.
struct LiveSequences {
    CausalLm& m;
    std::vector<int> ids;
    ~LiveSequences() {
        for (const int s : ids) m.release(s);
    }
};

// Records a sampled token; true when the sample goes on. `text` is the sample's decoded
// text so far (kept only with stop strings): byte-level decoding is per id, so the text
// grows by this id's bytes, and a stop string not found before can only end inside them.
bool take_token(Generation& g, std::string& text, const SampledToken& t, int step, const BpeTokenizer* tokenizer,
                const GenerateOptions& opt) {
    g.ids.push_back(t.token);
    g.logprobs.push_back(t.logprob);
    g.kept_mass.push_back(t.kept_mass);
    if (std::find(opt.stop_ids.begin(), opt.stop_ids.end(), t.token) != opt.stop_ids.end()) {
        g.finish = "stop_token";
        return false;
    }
    if (!opt.stop_strings.empty()) {
        const std::size_t before = text.size();
        text += tokenizer->decode({t.token});
        for (const std::string& ss : opt.stop_strings) {
            if (ss.empty()) continue;
            const std::size_t from = before >= ss.size() - 1 ? before - (ss.size() - 1) : 0;
            if (text.find(ss, from) != std::string::npos) {
                g.finish = "stop_string";
                return false;
            }
        }
    }
    if (step + 1 == opt.max_new) {
        g.finish = "length";
        return false;
    }
    return true;
}

// The batched decode over running samples: sample i starts from `first` logits row i,
// appends to sequence seq[i] and draws from *rngs[i]. A sample's final token is not fed.
std::vector<Generation> decode_samples(CausalLm& model, const BpeTokenizer* tokenizer, const std::vector<int>& seq,
                                       const std::vector<float>& first, const std::vector<SampleRng*>& rngs,
                                       const GenerateOptions& opt) {
    const std::size_t V = static_cast<std::size_t>(model.config().vocab_size), N = seq.size();
    std::vector<std::vector<float>> logits(N);
    for (std::size_t i = 0; i < N; ++i)
        logits[i].assign(first.begin() + static_cast<std::ptrdiff_t>(i * V),
                         first.begin() + static_cast<std::ptrdiff_t>((i + 1) * V));
    std::vector<Generation> out(N);
    std::vector<std::string> texts(N);
    std::vector<std::size_t> active(N);
    for (std::size_t i = 0; i < N; ++i) active[i] = i;
    if (opt.max_new == 0)
        for (auto& g : out) g.finish = "length";

    // Picks made by the device for the next step (forward_pick), else sampled here from
    // the logits; either way one uniform per sampled token from the sample's own stream.
    std::vector<SampledToken> picked(N);
    bool device_picks = false;
    for (int step = 0; step < opt.max_new && !active.empty(); ++step) {
        std::vector<std::size_t> next_active;
        std::vector<LmStep> batch;
        for (const std::size_t i : active) {
            Generation& g = out[i];
            if (opt.keep_logits) g.step_logits.push_back(logits[i]);
            const SampledToken t = device_picks ? picked[i] : sample_token(logits[i].data(), static_cast<int>(V), opt.sampling, *rngs[i]);
            if (!take_token(g, texts[i], t, step, tokenizer, opt)) continue;
            next_active.push_back(i);
            batch.push_back({seq[i], t.token});
        }
        active = next_active;
        if (active.empty()) break;
        std::vector<int> rows(batch.size());
        for (std::size_t i = 0; i < rows.size(); ++i) rows[i] = static_cast<int>(i);
        if (!opt.keep_logits && model.picks_on_device()) {
            std::vector<double> uniforms;
            if (!opt.sampling.greedy)
                for (const std::size_t i : active) uniforms.push_back(rngs[i]->uniform());
            std::vector<SampledToken> got;
            if (!model.forward_pick(batch, rows, opt.sampling, uniforms, &got) || got.size() != active.size())
                throw ModelError("generate: the device did not pick the next tokens");
            for (std::size_t k = 0; k < active.size(); ++k) picked[active[k]] = got[k];
            device_picks = true;
            continue;
        }
        const std::vector<float> lg = model.forward(batch, rows);
        for (std::size_t i = 0; i < active.size(); ++i)
            logits[active[i]].assign(lg.begin() + static_cast<std::ptrdiff_t>(i * V),
                                     lg.begin() + static_cast<std::ptrdiff_t>((i + 1) * V));
    }
    return out;
}

// Prefills every prompt in one forward, forks each into `samples` sequences and decodes all
// running samples together. prompt_logits (single prompt only): every prompt row's logits.
std::vector<std::vector<Generation>> run_generation(CausalLm& model, const BpeTokenizer* tokenizer,
                                                    const std::vector<std::span<const int>>& prompts, int samples,
                                                    const GenerateOptions& opt, std::uint64_t first_sample,
                                                    std::vector<float>* prompt_logits) {
    check_options(tokenizer, samples, opt);
    const int V = model.config().vocab_size;
    const std::size_t P = prompts.size(), K = static_cast<std::size_t>(samples);
    for (const auto& p : prompts) check_prompt(p, V);
    LiveSequences live{model, {}};

    std::vector<LmStep> steps;
    std::vector<int> out_rows, base(P);
    for (std::size_t p = 0; p < P; ++p) {
        base[p] = model.new_sequence();
        live.ids.push_back(base[p]);
        for (std::size_t i = 0; i < prompts[p].size(); ++i) {
            if (prompt_logits || i + 1 == prompts[p].size()) out_rows.push_back(static_cast<int>(steps.size()));
            steps.push_back({base[p], prompts[p][i]});
        }
    }
    std::vector<float> first = P ? model.forward(steps, out_rows) : std::vector<float>{};
    if (prompt_logits) {
        *prompt_logits = first;
        first.assign(prompt_logits->end() - V, prompt_logits->end());
    }

    // Sample (p, s) is flat index p * K + s.
    std::vector<int> seq(P * K);
    std::vector<float> firsts(P * K * static_cast<std::size_t>(V));
    std::vector<SampleRng> rngs;
    rngs.reserve(P * K);
    std::vector<SampleRng*> rng_ptrs;
    for (std::size_t p = 0; p < P; ++p)
        for (std::size_t s = 0; s < K; ++s) {
            const std::size_t i = p * K + s;
            seq[i] = s == 0 ? base[p] : model.fork(base[p]);  // shared prefix
            if (s > 0) live.ids.push_back(seq[i]);
            std::copy(first.begin() + static_cast<std::ptrdiff_t>(p * V), first.begin() + static_cast<std::ptrdiff_t>((p + 1) * V),
                      firsts.begin() + static_cast<std::ptrdiff_t>(i * V));
            rngs.emplace_back(opt.seed, first_sample + i);
            rng_ptrs.push_back(&rngs.back());
        }
    std::vector<Generation> flat = decode_samples(model, tokenizer, seq, firsts, rng_ptrs, opt);
    std::vector<std::vector<Generation>> out(P);
    for (std::size_t p = 0; p < P; ++p)
        for (std::size_t s = 0; s < K; ++s) out[p].push_back(std::move(flat[p * K + s]));
    return out;
}

}  // namespace

std::vector<Generation> generate(CausalLm& model, const BpeTokenizer* tokenizer, std::span<const int> prompt,
                                 int samples, const GenerateOptions& opt, std::uint64_t first_sample,
                                 std::vector<float>* prompt_logits) {
    return run_generation(model, tokenizer, {prompt}, samples, opt, first_sample, prompt_logits)[0];
}

std::vector<std::vector<Generation>> generate_many(CausalLm& model, const BpeTokenizer* tokenizer,
                                                   const std::vector<std::vector<int>>& prompts, int samples,
                                                   const GenerateOptions& opt, std::uint64_t first_sample) {
    std::vector<std::span<const int>> views(prompts.begin(), prompts.end());
    return run_generation(model, tokenizer, views, samples, opt, first_sample, nullptr);
}

std::vector<Generation> continue_many(CausalLm& model, const BpeTokenizer* tokenizer,
                                      const std::vector<Continuation>& items, const GenerateOptions& opt) {
    check_options(tokenizer, 1, opt);
    const int V = model.config().vocab_size;
    std::vector<LmStep> steps;
    std::vector<int> out_rows, seq;
    std::vector<SampleRng*> rngs;
    std::set<int> seen;
    for (const Continuation& c : items) {
        if (!seen.insert(c.seq).second) throw ModelError("continue: sequence " + std::to_string(c.seq) + " given twice");
        if (!c.rng) throw ModelError("continue: sequence " + std::to_string(c.seq) + " has no random stream");
        check_prompt(c.append, V);
        for (const int t : c.append) steps.push_back({c.seq, t});
        out_rows.push_back(static_cast<int>(steps.size()) - 1);
        seq.push_back(c.seq);
        rngs.push_back(c.rng);
    }
    if (items.empty()) return {};
    const std::vector<float> first = model.forward(steps, out_rows);
    return decode_samples(model, tokenizer, seq, first, rngs, opt);
}

std::vector<Generation> generate(const Qwen3Cpu& model, const BpeTokenizer* tokenizer, std::span<const int> prompt,
                                 int samples, const GenerateOptions& opt, std::uint64_t first_sample,
                                 std::vector<float>* prompt_logits) {
    Qwen3CpuLm lm(model);
    return generate(lm, tokenizer, prompt, samples, opt, first_sample, prompt_logits);
}

}  // namespace cadmate::model
