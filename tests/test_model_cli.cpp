// The model subcommands end to end: `tokenize` on a byte-level toy tokenizer (ids worked by
// hand), `lm` greedy on the numpy reference checkpoint (its reference continuation), and
// `generate` on a synthetic dataset: SPEC 9 lines that `cadmate reward` scores, one per
// sample, reproducible from the seed.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <array>
#include <set>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <sstream>

#include "cli_runner.hpp"
#include "model/checkpoint/read_text.hpp"
#include "model/tokenizer/byte_level.hpp"
#include "model_test_util.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

using CliResult = cadmate::test::CliRun;
CliResult run_cli(const std::string& args) { return cadmate::test::run_cli(args, "cadmate-model-cli"); }

// Bytes are ids 0..255 (no merges); the three ChatML specials are 256..258.
std::string toy_tokenizer(const fs::path& dir) {
    json vocab = json::object();
    for (int b = 0; b < 256; ++b) vocab[cadmate::model::byte_to_unicode(static_cast<std::uint8_t>(b))] = b;
    const json j = {{"normalizer", nullptr},
                    {"pre_tokenizer", {{"type", "ByteLevel"}, {"add_prefix_space", false}, {"use_regex", true}}},
                    {"decoder", {{"type", "ByteLevel"}}},
                    {"model", {{"type", "BPE"}, {"vocab", vocab}, {"merges", json::array()}}},
                    {"added_tokens",
                     {{{"id", 256}, {"content", "<|im_start|>"}, {"special", true}},
                      {{"id", 257}, {"content", "<|im_end|>"}, {"special", true}},
                      {{"id", 258}, {"content", "<|endoftext|>"}, {"special", true}}}}};
    const fs::path p = dir / "tokenizer.json";
    cadmate::model_test::write_file(p, j.dump());
    return p.string();
}

}  // namespace

TEST(ModelCli, TokenizeAndLm) {
    const auto dir = cadmate::model_test::temp_dir("cli");
    const std::string tok = toy_tokenizer(dir);
    CliResult r = run_cli("tokenize --tokenizer " + tok + " --text 'hi <|im_end|>'");
    ASSERT_EQ(r.status, 0);
    EXPECT_EQ(json::parse(r.out), json::parse("[104, 105, 32, 257]"));
    EXPECT_EQ(run_cli("tokenize --tokenizer " + tok).status, 2);
    EXPECT_EQ(run_cli("tokenize --tokenizer /nonexistent.json --text x").status, 1);

    const std::string model = cadmate::model_test::source_path("tests/fixtures/qwen3-numpy-tied-f16");
    const json ref = json::parse(cadmate::model::read_text_file(model + "/reference.json"));
    r = run_cli("lm --model " + model + " --ids 3,17,250,42,7 --greedy --max-new 8 --ignore-eos");
    ASSERT_EQ(r.status, 0);
    const json out = json::parse(r.out);
    EXPECT_EQ(out["ids"], ref["cases"][0]["greedy"]);
    EXPECT_TRUE(out["text"].is_null());  // the fixture has no tokenizer.json
    EXPECT_EQ(out["logprobs"].size(), 8u);
    EXPECT_EQ(run_cli("lm --model " + model + " --prompt hi").status, 1);  // no tokenizer
    EXPECT_EQ(run_cli("lm --model " + model + " --ids 1,x").status, 1);
    EXPECT_EQ(run_cli("lm --model " + model + " --ids 1 --prompt a").status, 2);
    fs::remove_all(dir);
}

TEST(ModelCli, GenerateWritesScorableRollouts) {
    const auto dir = cadmate::model_test::temp_dir("gen");
    const std::string tok = toy_tokenizer(dir);
    const std::string model = cadmate::model_test::source_path("tests/fixtures/qwen3-numpy-tied-f16");
    ASSERT_EQ(run_cli("synth --out " + (dir / "ds").string() + " --count 2 --parts 2-3 --seed 4").status, 0);
    const std::string base = "generate --model " + model + " --tokenizer " + tok + " --dataset " + (dir / "ds").string() +
                             " --samples 3 --max-new 6";
    // The random model is nearly deterministic after a long prompt; a high temperature makes
    // the seed visible in the samples.
    const std::string sampled = base + " --device cpu --temperature 100";
    ASSERT_EQ(run_cli(sampled + " --seed 9 --out " + (dir / "a.jsonl").string()).status, 0);
    ASSERT_EQ(run_cli(sampled + " --seed 9 --out " + (dir / "b.jsonl").string()).status, 0);
    ASSERT_EQ(run_cli(sampled + " --seed 10 --out " + (dir / "c.jsonl").string()).status, 0);
    const std::string a = cadmate::model::read_text_file((dir / "a.jsonl").string());
    EXPECT_EQ(a, cadmate::model::read_text_file((dir / "b.jsonl").string()));
    EXPECT_NE(a, cadmate::model::read_text_file((dir / "c.jsonl").string()));
    std::istringstream in(a);
    std::string line;
    int n = 0;
    std::set<std::string> groups;
    while (std::getline(in, line)) {
        const json j = json::parse(line);
        EXPECT_EQ(j["mode"], "plain");
        EXPECT_EQ(j["rollout"], n % 3);
        groups.insert(j["assembly"].get<std::string>());
        ASSERT_EQ(j["token_ids"].size(), j["logprobs"].size());
        EXPECT_GE(j["token_ids"].size(), 1u);
        EXPECT_LE(j["token_ids"].size(), 6u);
        for (const auto& lp : j["logprobs"]) EXPECT_LE(lp.get<double>(), 0.0);
        ++n;
    }
    EXPECT_EQ(n, 6);
    EXPECT_EQ(groups.size(), 2u);
    // The reward engine reads them: one rewards line per rollout, token_ids passed through.
    const CliResult rw = run_cli("reward --dataset " + (dir / "ds").string() + " --rollouts " + (dir / "a.jsonl").string() +
                           " --collisions off");
    ASSERT_EQ(rw.status, 0);
    std::istringstream rin(rw.out);
    int m = 0;
    while (std::getline(rin, line)) {
        const json j = json::parse(line);
        EXPECT_TRUE(j.contains("reward")) << line;
        ++m;
    }
    EXPECT_EQ(m, 6);
    EXPECT_EQ(run_cli(base + " --device cuda --out " + (dir / "d.jsonl").string()).status, 1);
    fs::remove_all(dir);
}
