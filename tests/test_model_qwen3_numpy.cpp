// CPU Qwen3 forward against the float64 numpy reference of tests/qwen3_ref/
// make_numpy_reference.py (tied F16 single file; untied BF16 sharded, head_dim != hidden/heads):
// every position's logits to 1e-4, the greedy continuation token for token, and the KV-cache
// paths (split prefill, batched decode of two sequences) against the same numbers.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "model/checkpoint/read_text.hpp"
#include "model/common/model_error.hpp"
#include "model/generate/generate.hpp"
#include "model_test_util.hpp"

using namespace cadmate::model;

namespace {

struct Case {
    std::vector<int> prompt, greedy;
    std::vector<std::vector<double>> logits;  // [position][vocab]
};

std::vector<Case> load_cases(const std::string& dir) {
    const auto j = nlohmann::json::parse(read_text_file(dir + "/reference.json"));
    std::vector<Case> out;
    for (const auto& c : j["cases"])
        out.push_back({c["prompt"].get<std::vector<int>>(), c["greedy"].get<std::vector<int>>(),
                       c["logits"].get<std::vector<std::vector<double>>>()});
    return out;
}

double max_abs_diff(const float* got, const std::vector<double>& want) {
    double m = 0;
    for (std::size_t i = 0; i < want.size(); ++i) m = std::max(m, std::abs(static_cast<double>(got[i]) - want[i]));
    return m;
}

class Qwen3Numpy : public ::testing::TestWithParam<const char*> {};

}  // namespace

TEST_P(Qwen3Numpy, LogitsGreedyAndCachePaths) {
    const std::string dir = cadmate::model_test::source_path(std::string("tests/fixtures/") + GetParam());
    const Qwen3Cpu model(load_qwen3_weights(Checkpoint(dir)));
    const int V = model.config().vocab_size;
    const auto cases = load_cases(dir);
    ASSERT_EQ(cases.size(), 2u);
    for (const Case& c : cases) {
        // Whole-prompt prefill, every position.
        KVCache cache = model.new_cache();
        const auto all = model.prefill(cache, c.prompt, true);
        ASSERT_EQ(all.size(), c.prompt.size() * static_cast<std::size_t>(V));
        for (std::size_t t = 0; t < c.prompt.size(); ++t)
            EXPECT_LT(max_abs_diff(all.data() + t * V, c.logits[t]), 1e-4) << GetParam() << " position " << t;
        // Split prefill: the second half attends to the first half through the cache.
        KVCache split = model.new_cache();
        const std::size_t h = c.prompt.size() / 2;
        model.prefill(split, std::span<const int>(c.prompt).first(h));
        const auto rest = model.prefill(split, std::span<const int>(c.prompt).subspan(h), true);
        for (std::size_t t = h; t < c.prompt.size(); ++t)
            EXPECT_LT(max_abs_diff(rest.data() + (t - h) * V, c.logits[t]), 1e-4) << "split prefill, position " << t;
        // Greedy continuation through generate (prefill + cached decode steps).
        GenerateOptions g;
        g.max_new = 8;
        g.sampling.greedy = true;
        const auto gen = generate(model, nullptr, c.prompt, 1, g);
        EXPECT_EQ(gen[0].ids, c.greedy) << GetParam();
        EXPECT_EQ(gen[0].finish, "length");
    }
    // Batched decode: both prompts advance one step together; each row must equal the
    // reference logits of its own sequence at its own position.
    KVCache a = model.new_cache(), b = model.new_cache();
    const auto& ca = cases[0];
    const auto& cb = cases[1];
    model.prefill(a, std::span<const int>(ca.prompt).first(ca.prompt.size() - 1));
    model.prefill(b, std::span<const int>(cb.prompt).first(cb.prompt.size() - 1));
    KVCache* ptrs[] = {&a, &b};
    const int toks[] = {ca.prompt.back(), cb.prompt.back()};
    const auto batch = model.decode(ptrs, toks);
    EXPECT_LT(max_abs_diff(batch.data(), ca.logits.back()), 1e-4);
    EXPECT_LT(max_abs_diff(batch.data() + V, cb.logits.back()), 1e-4);
    EXPECT_EQ(a.length(), static_cast<int>(ca.prompt.size()));
    EXPECT_EQ(b.length(), static_cast<int>(cb.prompt.size()));
    KVCache* twice[] = {&a, &a};
    EXPECT_THROW(model.decode(twice, toks), ModelError);
    const int out_of_vocab[] = {V};
    EXPECT_THROW(model.prefill(a, out_of_vocab), ModelError);
}

INSTANTIATE_TEST_SUITE_P(Fixtures, Qwen3Numpy, ::testing::Values("qwen3-numpy-tied-f16", "qwen3-numpy-untied-bf16"));

TEST(Qwen3Numpy, StopTokenEndsAndSamplesShareThePrefix) {
    const std::string dir = cadmate::model_test::source_path("tests/fixtures/qwen3-numpy-tied-f16");
    const Qwen3Cpu model(load_qwen3_weights(Checkpoint(dir)));
    const auto cases = load_cases(dir);
    GenerateOptions g;
    g.max_new = 8;
    g.sampling.greedy = true;
    g.stop_ids = {cases[0].greedy[2]};
    const auto gen = generate(model, nullptr, cases[0].prompt, 3, g);
    ASSERT_EQ(gen.size(), 3u);
    for (const auto& s : gen) {  // greedy: every sample identical, ending at the stop token (kept)
        const auto first = std::find(cases[0].greedy.begin(), cases[0].greedy.end(), g.stop_ids[0]);
        EXPECT_EQ(s.ids, std::vector<int>(cases[0].greedy.begin(), first + 1));
        EXPECT_EQ(s.finish, "stop_token");
        EXPECT_EQ(s.logprobs.size(), s.ids.size());
    }
}
