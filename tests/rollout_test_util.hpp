// What the `cadmate rollout` CLI tests share (test_rollout.cpp on the text model,
// test_rollout_vision.cpp on Qwen3-VL): a byte-level tokenizer.json, the three seeded runs
// that show a rollout file is reproducible from its seed, and `cadmate reward` on the file
// against the rewards --score wrote beside it.
#pragma once

#include <gtest/gtest.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cli_runner.hpp"
#include "data/dataset_io.hpp"
#include "model/checkpoint/read_text.hpp"
#include "model/tokenizer/byte_level.hpp"
#include "model_test_util.hpp"

namespace cadmate::rollout_test {

// Each test file's run_cli (its own stderr log).
using RunCli = test::CliRun (*)(const std::string& args);

// A byte-level BPE's tokenizer.json: bytes are ids 0..255 (no merges), then the ChatML
// specials 256..258, then the `extra` added tokens ({id, content, special} objects) in order.
inline std::string byte_tokenizer_json(const nlohmann::json& extra = nlohmann::json::array()) {
    using nlohmann::json;
    json vocab = json::object();
    for (int b = 0; b < 256; ++b) vocab[model::byte_to_unicode(static_cast<std::uint8_t>(b))] = b;
    json added = {{{"id", 256}, {"content", "<|im_start|>"}, {"special", true}},
                  {{"id", 257}, {"content", "<|im_end|>"}, {"special", true}},
                  {{"id", 258}, {"content", "<|endoftext|>"}, {"special", true}}};
    for (const json& t : extra) added.push_back(t);
    return json{{"normalizer", nullptr},
                {"pre_tokenizer", {{"type", "ByteLevel"}, {"add_prefix_space", false}, {"use_regex", true}}},
                {"decoder", {{"type", "ByteLevel"}}},
                {"model", {{"type", "BPE"}, {"vocab", vocab}, {"merges", json::array()}}},
                {"added_tokens", added}}
        .dump();
}

// Writes dir/tokenizer.json; its path.
inline std::string write_tokenizer(const std::filesystem::path& dir, const std::string& json_text) {
    const auto p = dir / "tokenizer.json";
    model_test::write_file(p, json_text);
    return p.string();
}

struct SeededRollouts {
    std::string a;                      // dir/a.jsonl: --seed 7 --score
    std::vector<nlohmann::json> lines;  // a's lines
    Dataset ds;                         // dir/ds, without meshes
};

// Runs `base` (a rollout over dir/ds, without --seed and --out) three times: --seed 7 --score
// into dir/a.jsonl; --seed 7 and `again` into b.jsonl, which must be a's bytes; --seed 8 into
// c.jsonl, which must differ. A fatal failure when a run fails or a has not `count` lines:
// call it under ASSERT_NO_FATAL_FAILURE.
inline void run_seeded(RunCli run, const std::string& base, const std::filesystem::path& dir, const std::string& again,
                       std::size_t count, SeededRollouts& out) {
    ASSERT_EQ(run(base + " --seed 7 --score --out " + (dir / "a.jsonl").string()).status, 0);
    ASSERT_EQ(run(base + " --seed 7" + again + " --out " + (dir / "b.jsonl").string()).status, 0);
    ASSERT_EQ(run(base + " --seed 8 --out " + (dir / "c.jsonl").string()).status, 0);
    out.a = model::read_text_file((dir / "a.jsonl").string());
    EXPECT_EQ(out.a, model::read_text_file((dir / "b.jsonl").string()));
    EXPECT_NE(out.a, model::read_text_file((dir / "c.jsonl").string()));
    LoadOptions lo;
    lo.load_meshes = false;
    out.ds = load_dataset((dir / "ds").string(), lo);
    out.lines = test::json_lines(out.a);
    ASSERT_EQ(out.lines.size(), count);
}

// `cadmate reward` on dir/a.jsonl prints the rewards --score wrote beside it
// (a.rewards.jsonl), byte for byte; `rewards` gets its lines. Call it under
// ASSERT_NO_FATAL_FAILURE.
inline void expect_reward_as_score(RunCli run, const std::filesystem::path& dir, std::vector<nlohmann::json>& rewards) {
    const test::CliRun rw = run("reward --dataset " + (dir / "ds").string() + " --rollouts " + (dir / "a.jsonl").string());
    ASSERT_EQ(rw.status, 0);
    EXPECT_EQ(rw.out, model::read_text_file((dir / "a.rewards.jsonl").string()));
    rewards = test::json_lines(rw.out);
}

}  // namespace cadmate::rollout_test
