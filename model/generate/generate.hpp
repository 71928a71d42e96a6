// Autoregressive generation on a CausalLm: one prefill of the prompt, its KV cache forked
// to each of K samples, then batched decode steps over the samples still running; and the
// same decode continuing sequences that are already live (multi-turn rollouts).
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "model/qwen3/causal_lm.hpp"
#include "model/qwen3/qwen3_cpu.hpp"
#include "model/sampling/sampler.hpp"
#include "model/tokenizer/bpe_tokenizer.hpp"

namespace cadmate::model {

struct GenerateOptions {
    int max_new = 256;
    SamplingParams sampling;
    std::uint64_t seed = 0;
    std::vector<int> stop_ids;                // generation ends after emitting one (kept in ids)
    std::vector<std::string> stop_strings;    // ends once the decoded text contains one (needs a tokenizer)
    bool keep_logits = false;                 // record each step's raw logits (debugging, golden checks)
};

struct Generation {
    std::vector<int> ids;        // generated tokens only
    std::vector<float> logprobs;  // one per id: log_softmax(logits / T)[id]
    std::vector<float> kept_mass;
    std::string finish;  // "stop_token" | "stop_string" | "length"
    std::vector<std::vector<float>> step_logits;
};

// Sample i of this call uses the random stream (seed, first_sample + i). Runs on any
// CausalLm (CPU or CUDA); the prompt is prefilled once and forked into the samples.
std::vector<Generation> generate(CausalLm& model, const BpeTokenizer* tokenizer, std::span<const int> prompt,
                                 int samples, const GenerateOptions& opt, std::uint64_t first_sample = 0,
                                 std::vector<float>* prompt_logits = nullptr);
// Several prompts at once (one prefill batch, then decode steps over every running sample of
// every prompt): result[p][s] uses the random stream (seed, first_sample + p * samples + s).
std::vector<std::vector<Generation>> generate_many(CausalLm& model, const BpeTokenizer* tokenizer,
                                                   const std::vector<std::vector<int>>& prompts, int samples,
                                                   const GenerateOptions& opt, std::uint64_t first_sample = 0);
// Continuing live sequences (multi-turn rollouts): each item's `append` tokens (at least one)
// are fed first, all items in one forward, and the logits of each item's last appended token
// start its generation; then the same batched decode as generate_many. `rng` is the item's
// own stream, advanced in place, so a conversation's turns draw from one continuing stream.
// The sequences stay live (the caller owns and releases them). Afterwards a sequence holds
// what it held, `append`, and every generated id but the last one: a generation's final
// token is never fed, so start the next call's `append` with it.
struct Continuation {
    int seq = 0;
    std::vector<int> append;
    SampleRng* rng = nullptr;
};
std::vector<Generation> continue_many(CausalLm& model, const BpeTokenizer* tokenizer,
                                      const std::vector<Continuation>& items, const GenerateOptions& opt);
// The CPU forward (wrapped in a Qwen3CpuLm).
std::vector<Generation> generate(const Qwen3Cpu& model, const BpeTokenizer* tokenizer, std::span<const int> prompt,
                                 int samples, const GenerateOptions& opt, std::uint64_t first_sample = 0,
                                 std::vector<float>* prompt_logits = nullptr);

}  // namespace cadmate::model
