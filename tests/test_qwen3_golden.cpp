// Golden check against transformers: tiny random Qwen3ForCausalLM checkpoints written by
// scripts/make_qwen3_fixture.py with save_pretrained (fp32), with HF's logits for fixed
// prompts and 8 greedy tokens. Logits to 1e-4, greedy tokens exactly. Skipped, with a
// message, until the fixture directories exist (the script needs torch + transformers).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "model/checkpoint/read_text.hpp"
#include "model/generate/generate.hpp"
#include "model_test_util.hpp"

using namespace cadmate::model;

class Qwen3Golden : public ::testing::TestWithParam<const char*> {};

TEST_P(Qwen3Golden, MatchesTransformers) {
    const std::string dir = cadmate::model_test::source_path(std::string("tests/fixtures/") + GetParam());
    if (!std::filesystem::exists(dir + "/golden.json"))
        GTEST_SKIP() << dir << " absent: run scripts/make_qwen3_fixture.py on a machine with torch + transformers";
    const Qwen3Cpu model(load_qwen3_weights(Checkpoint(dir)));
    const int V = model.config().vocab_size;
    const auto j = nlohmann::json::parse(read_text_file(dir + "/golden.json"));
    ASSERT_FALSE(j["cases"].empty());
    for (const auto& c : j["cases"]) {
        const auto prompt = c["prompt"].get<std::vector<int>>();
        const auto want = c["logits"].get<std::vector<std::vector<double>>>();
        KVCache cache = model.new_cache();
        const auto got = model.prefill(cache, prompt, true);
        ASSERT_EQ(want.size(), prompt.size());
        for (std::size_t t = 0; t < prompt.size(); ++t) {
            ASSERT_EQ(want[t].size(), static_cast<std::size_t>(V));
            double m = 0;
            for (int v = 0; v < V; ++v) m = std::max(m, std::abs(got[t * V + v] - want[t][static_cast<std::size_t>(v)]));
            EXPECT_LT(m, 1e-4) << GetParam() << " position " << t;
        }
        GenerateOptions g;
        g.max_new = static_cast<int>(c["greedy"].size());
        g.sampling.greedy = true;
        EXPECT_EQ(generate(model, nullptr, prompt, 1, g)[0].ids, c["greedy"].get<std::vector<int>>()) << GetParam();
    }
}

INSTANTIATE_TEST_SUITE_P(Fixtures, Qwen3Golden, ::testing::Values("qwen3-tiny-tied", "qwen3-tiny-untied"));
