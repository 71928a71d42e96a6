#include "model/sampling/sampler.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <vector>

#include "model/common/model_error.hpp"

namespace cadmate::model {

namespace {
std::uint64_t splitmix(std::uint64_t& x) {
    std::uint64_t z = (x += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}
}  // namespace

SampleRng::SampleRng(std::uint64_t seed, std::uint64_t sample) : state_(seed) {
    std::uint64_t s = seed ^ (sample * 0xD1B54A32D192ED03ull);
    state_ = splitmix(s);
}

double SampleRng::uniform() { return static_cast<double>(splitmix(state_) >> 11) * 0x1.0p-53; }

void validate(const SamplingParams& p) {
    if (p.greedy) return;
    if (!(p.temperature > 0) || !std::isfinite(p.temperature)) throw ModelError("temperature must be > 0");
    if (!(p.top_p > 0 && p.top_p <= 1)) throw ModelError("top-p must be in (0, 1]");
    if (p.top_k < 0) throw ModelError("top-k must be >= 0");
}

SampledToken sample_token(const float* logits, int vocab, const SamplingParams& p, SampleRng& rng) {
    validate(p);
    const double T = p.greedy ? 1.0 : p.temperature;
    double mx = -INFINITY;
    for (int i = 0; i < vocab; ++i) mx = std::max(mx, static_cast<double>(logits[i]) / T);
    double z = 0;
    for (int i = 0; i < vocab; ++i) z += std::exp(static_cast<double>(logits[i]) / T - mx);
    const double log_z = mx + std::log(z);
    auto logprob = [&](int i) { return static_cast<float>(static_cast<double>(logits[i]) / T - log_z); };

    if (p.greedy) {
        const int best = static_cast<int>(std::max_element(logits, logits + vocab) - logits);  // first max on ties
        return {best, logprob(best), 1.0f};
    }
    // Candidates in descending logit order (ties: lower id first), cut by top-k then top-p.
    std::vector<int> idx(static_cast<std::size_t>(vocab));
    std::iota(idx.begin(), idx.end(), 0);
    const auto desc = [&](int a, int b) { return logits[a] > logits[b] || (logits[a] == logits[b] && a < b); };
    std::size_t keep = idx.size();
    if (p.top_k > 0 && static_cast<std::size_t>(p.top_k) < keep) {
        keep = static_cast<std::size_t>(p.top_k);
        std::partial_sort(idx.begin(), idx.begin() + static_cast<std::ptrdiff_t>(keep), idx.end(), desc);
    } else {
        std::sort(idx.begin(), idx.end(), desc);
    }
    // Probabilities renormalised over the top-k set (transformers masks, then softmaxes).
    std::vector<double> pr(keep);
    double zk = 0;
    for (std::size_t i = 0; i < keep; ++i) zk += (pr[i] = std::exp(static_cast<double>(logits[idx[i]]) / T - mx));
    if (p.top_p < 1) {
        // Keep the smallest prefix whose mass reaches top_p (the crossing token included).
        double cum = 0;
        std::size_t n = 0;
        while (n < keep) {
            cum += pr[n] / zk;
            ++n;
            if (cum >= p.top_p) break;
        }
        keep = std::max<std::size_t>(n, 1);
    }
    double zkept = 0;
    for (std::size_t i = 0; i < keep; ++i) zkept += pr[i];
    const double u = rng.uniform() * zkept;
    double acc = 0;
    std::size_t pick = keep - 1;
    for (std::size_t i = 0; i < keep; ++i) {
        acc += pr[i];
        if (u < acc) {
            pick = i;
            break;
        }
    }
    const int tok = idx[pick];
    return {tok, logprob(tok), static_cast<float>(zkept / z)};
}

}  // namespace cadmate::model
