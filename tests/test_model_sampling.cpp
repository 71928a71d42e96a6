// Sampling: logprobs against log_softmax(logits / T) computed here, top-k/top-p keep sets
// worked by hand, empirical frequencies against the renormalised distribution, and
// per-sample reproducibility.
#include <gtest/gtest.h>

#include <cmath>
#include <map>

#include "model/common/model_error.hpp"
#include "model/sampling/sampler.hpp"

using namespace cadmate::model;

namespace {
const std::vector<float> kLogits = {2.0f, 1.0f, 0.5f, -1.0f, 3.0f};  // order by value: 4, 0, 1, 2, 3

double log_softmax(const std::vector<float>& l, int i, double T) {
    double z = 0;
    for (const float x : l) z += std::exp(x / T);
    return l[static_cast<std::size_t>(i)] / T - std::log(z);
}
}  // namespace

TEST(ModelSampling, GreedyIsArgmaxWithItsLogprob) {
    SampleRng rng(1, 0);
    SamplingParams p;
    p.greedy = true;
    const auto t = sample_token(kLogits.data(), 5, p, rng);
    EXPECT_EQ(t.token, 4);
    EXPECT_NEAR(t.logprob, log_softmax(kLogits, 4, 1.0), 1e-6);
}

TEST(ModelSampling, LogprobIsUnderTheFullSoftmaxAtTemperature) {
    SamplingParams p;
    p.temperature = 0.7f;
    p.top_k = 2;  // sampling from {4, 0}, but logprob still over all five tokens
    SampleRng rng(7, 3);
    for (int i = 0; i < 50; ++i) {
        const auto t = sample_token(kLogits.data(), 5, p, rng);
        ASSERT_TRUE(t.token == 4 || t.token == 0);
        EXPECT_NEAR(t.logprob, log_softmax(kLogits, t.token, 0.7), 1e-6);
        EXPECT_NEAR(t.kept_mass, std::exp(log_softmax(kLogits, 4, 0.7)) + std::exp(log_softmax(kLogits, 0, 0.7)), 1e-6);
    }
}

TEST(ModelSampling, TopPKeepsTheSmallestPrefixReachingP) {
    // T = 1 probabilities: p4 = .6364, p0 = .2341, p1 = .0861, p2 = .0522, p3 = .0117.
    SamplingParams p;
    p.top_p = 0.8f;  // .6364 < .8 <= .8705: keeps {4, 0}
    SampleRng rng(11, 0);
    std::map<int, int> seen;
    for (int i = 0; i < 2000; ++i) ++seen[sample_token(kLogits.data(), 5, p, rng).token];
    EXPECT_EQ(seen.size(), 2u);
    EXPECT_TRUE(seen.count(4) && seen.count(0));
    p.top_p = 0.5f;  // the top token alone reaches it
    for (int i = 0; i < 200; ++i) EXPECT_EQ(sample_token(kLogits.data(), 5, p, rng).token, 4);
}

TEST(ModelSampling, FrequenciesFollowTheTemperedDistribution) {
    SamplingParams p;
    p.temperature = 2.0f;
    SampleRng rng(5, 9);
    const int n = 40000;
    std::vector<int> count(5);
    for (int i = 0; i < n; ++i) ++count[static_cast<std::size_t>(sample_token(kLogits.data(), 5, p, rng).token)];
    for (int i = 0; i < 5; ++i) {
        const double q = std::exp(log_softmax(kLogits, i, 2.0));
        const double sd = std::sqrt(q * (1 - q) / n);
        EXPECT_NEAR(count[static_cast<std::size_t>(i)] / static_cast<double>(n), q, 5 * sd) << "token " << i;
    }
}

TEST(ModelSampling, SeedsAreReproduciblePerSample) {
    auto draws = [](std::uint64_t seed, std::uint64_t sample) {
        SampleRng rng(seed, sample);
        SamplingParams p;
        std::vector<int> out;
        for (int i = 0; i < 64; ++i) out.push_back(sample_token(kLogits.data(), 5, p, rng).token);
        return out;
    };
    EXPECT_EQ(draws(42, 3), draws(42, 3));
    EXPECT_NE(draws(42, 3), draws(42, 4));
    EXPECT_NE(draws(42, 3), draws(43, 3));
    SampleRng r(0, 0);
    for (int i = 0; i < 1000; ++i) {
        const double u = r.uniform();
        ASSERT_TRUE(u >= 0 && u < 1);
    }
}

TEST(ModelSampling, RejectsBadParameters) {
    SampleRng rng(0, 0);
    SamplingParams p;
    p.temperature = 0;
    EXPECT_THROW(sample_token(kLogits.data(), 5, p, rng), ModelError);
    p.temperature = 1;
    p.top_p = 1.5f;
    EXPECT_THROW(sample_token(kLogits.data(), 5, p, rng), ModelError);
}
