// Next-token sampling as transformers' generate does it (temperature, then top-k, then
// top-p), with the sampled token's logprob under the FULL softmax at that temperature,
// log_softmax(logits / T): what the RL trainer recomputes for the same token.
#pragma once

#include <cstdint>

namespace cadmate::model {

struct SamplingParams {
    bool greedy = false;      // argmax; its logprob is log_softmax(logits) (T = 1)
    float temperature = 1.0f;  // > 0
    float top_p = 1.0f;        // (0, 1]
    int top_k = 0;             // 0 = off
};

// A per-sample random stream: splitmix64 seeded from (seed, sample index), so a sample's
// draws never depend on which other samples share its batch.
class SampleRng {
public:
    SampleRng(std::uint64_t seed, std::uint64_t sample);
    double uniform();  // [0, 1), 53 bits

private:
    std::uint64_t state_;
};

struct SampledToken {
    int token = 0;
    float logprob = 0;    // log_softmax(logits / T)[token]
    float kept_mass = 1;  // probability mass (at T) of the tokens top-k/top-p kept
};

SampledToken sample_token(const float* logits, int vocab, const SamplingParams& p, SampleRng& rng);
void validate(const SamplingParams& p);  // throws ModelError on out-of-range parameters

}  // namespace cadmate::model
