// Vision mode of `cadmate rollout` with Qwen3-VL on the CPU (issue 11): the message encoder
// (images -> <|vision_start|> <|image_pad|> x N <|vision_end|> with N worked by hand, their
// features = transformers' golden vision outputs, the same logits as a prefill with the
// golden features, special tokens checked against config.json, bad input refused with
// nothing queued), and the CLI end to end on the tiny Qwen3-VL fixture over synthetic
// assemblies: image runs per turn, scored by `cadmate reward` as --score does, the same
// seed giving the same file; text mode and the flags a VL checkpoint refuses.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>

#include "cli_runner.hpp"
#include "data/dataset_io.hpp"
#include "device/device_select.hpp"
#include "model/checkpoint/checkpoint.hpp"
#include "model/checkpoint/read_text.hpp"
#include "model/common/model_error.hpp"
#include "model/generate/cot_prompt.hpp"
#include "model/tokenizer/byte_level.hpp"
#include "model/vision/vision_weights.hpp"
#include "model/vl/qwen3vl_lm.hpp"
#include "model/vl/vl_message_encoder.hpp"
#include "model_test_util.hpp"
#include "rollout_test_util.hpp"
#include "vl_test_util.hpp"

namespace fs = std::filesystem;
using nlohmann::json;
using namespace cadmate;

namespace {

constexpr int kImage = 290, kVideo = 291, kStart = 292, kEnd = 293;  // the fixture's config.json

using cadmate::vl_test::fixture_dir;

// Bytes are ids 0..255 (no merges), the ChatML specials 256..258 and Qwen3-VL's vision
// specials at `image` (the pad), then video, vision_start, vision_end; `drop_end` leaves
// <|vision_end|> out.
std::string vl_tokenizer_json(int image = kImage, bool drop_end = false) {
    json extra = {{{"id", image}, {"content", "<|image_pad|>"}, {"special", true}},
                  {{"id", kVideo}, {"content", "<|video_pad|>"}, {"special", true}},
                  {{"id", kStart}, {"content", "<|vision_start|>"}, {"special", true}}};
    if (!drop_end) extra.push_back({{"id", kEnd}, {"content", "<|vision_end|>"}, {"special", true}});
    return rollout_test::byte_tokenizer_json(extra);
}

model::BpeTokenizer vl_tokenizer(int image = kImage, bool drop_end = false) {
    return model::BpeTokenizer::from_json_text(vl_tokenizer_json(image, drop_end), "vl tokenizer");
}

// The fixture's image0 (64 x 64 RGB, raw bytes beside the PNG).
std::shared_ptr<const model::RgbImage> fixture_image0() {
    std::ifstream f(fixture_dir() + "/image0.rgb", std::ios::binary);
    auto im = std::make_shared<model::RgbImage>();
    im->width = im->height = 64;
    im->rgb.assign(std::istreambuf_iterator<char>(f), {});
    return im;
}

using cadmate::vl_test::floats2d;

double max_abs(const std::vector<float>& a, const std::vector<float>& b) {
    EXPECT_EQ(a.size(), b.size());
    double m = 0;
    for (std::size_t i = 0; i < a.size() && i < b.size(); ++i) m = std::max(m, std::abs(double(a[i]) - double(b[i])));
    return m;
}

// What the encoder queued, per sequence.
struct RecordingQueue final : model::ImageFeatureQueue {
    void queue_images(int seq, std::vector<std::shared_ptr<const model::ImageFeatures>> images) override {
        for (auto& im : images) got[seq].push_back(std::move(im));
    }
    std::map<int, std::vector<std::shared_ptr<const model::ImageFeatures>>> got;
};

struct Fixture {
    model::Qwen3VLCpu vl{fixture_dir()};
    model::Qwen3VLVisionCpu vision{
        model::load_vision_weights(model::Checkpoint(fixture_dir(), vl.config().text), vl.config().vision)};
    model::ImageProcessorConfig pre = model::load_image_processor_config(fixture_dir() + "/preprocessor_config.json");
};

#define REQUIRE_VL_FIXTURE()                                 \
    if (!fs::exists(fixture_dir() + "/model.safetensors")) \
    GTEST_SKIP() << fixture_dir() << " absent: run scripts/make_qwen3vl_fixture.py"

// Lengths of the runs of the image token, each checked to sit between vision_start and
// vision_end.
std::vector<int> image_runs(const std::vector<int>& ids) {
    std::vector<int> runs;
    for (std::size_t i = 0; i < ids.size();) {
        if (ids[i] != kImage) {
            ++i;
            continue;
        }
        std::size_t r = i;
        while (r < ids.size() && ids[r] == kImage) ++r;
        EXPECT_TRUE(i > 0 && ids[i - 1] == kStart && r < ids.size() && ids[r] == kEnd) << "run at " << i;
        runs.push_back(static_cast<int>(r - i));
        i = r;
    }
    return runs;
}

}  // namespace

TEST(Qwen3VlEncoder, ImagesBecomeVisionRunsWithTheGoldenFeatures) {
    REQUIRE_VL_FIXTURE();
    Fixture fx;
    const model::BpeTokenizer tok = vl_tokenizer();
    RecordingQueue q;
    model::Qwen3VLMessageEncoder enc(tok, fx.vl.config(), fx.vision, fx.pre, q, "vl tokenizer");
    const auto img = fixture_image0();
    const model::Segments segs{model::Segment::of_text("<|im_start|>user\nA: "), model::Segment::of_image(img),
                               model::Segment::of_text(" and"), model::Segment::of_text(" "),
                               model::Segment::of_image(img), model::Segment::of_text("<|im_end|>\n")};
    const std::vector<int> ids = enc.encode(7, segs);
    // 64 x 64 pixels, 16-pixel patches: a 4 x 4 grid, merged 2 x 2: 4 tokens an image.
    const std::vector<int> run{kStart, kImage, kImage, kImage, kImage, kEnd};
    std::vector<int> want = tok.encode("<|im_start|>user\nA: ");
    want.insert(want.end(), run.begin(), run.end());
    for (const int t : tok.encode(" and ")) want.push_back(t);
    want.insert(want.end(), run.begin(), run.end());
    for (const int t : tok.encode("<|im_end|>\n")) want.push_back(t);
    EXPECT_EQ(ids, want);
    ASSERT_EQ(q.got.size(), 1u);
    ASSERT_EQ(q.got[7].size(), 2u);
    EXPECT_EQ(q.got[7][0], q.got[7][1]);  // the same image object is encoded once
    EXPECT_EQ(enc.encoder_runs(), 1u);

    const json g = json::parse(model::read_text_file(fixture_dir() + "/golden.json"));
    const json& g0 = g["images"][0];
    ASSERT_EQ(g0["file"], "image0.png");
    const model::ImageFeatures& f = *q.got[7][0];
    EXPECT_EQ(f.grid.t, 1);
    EXPECT_EQ(f.grid.h, 4);
    EXPECT_EQ(f.grid.w, 4);
    EXPECT_LT(max_abs(f.embeds, floats2d(g0["embeds"])), 1e-4);
    ASSERT_EQ(f.deepstack.size(), g0["deepstack"].size());
    for (std::size_t l = 0; l < f.deepstack.size(); ++l) EXPECT_LT(max_abs(f.deepstack[l], floats2d(g0["deepstack"][l])), 1e-4);

    // Through the language model: the same logits as one prefill with the golden features.
    model::Qwen3VLCpuLm lm(fx.vl);
    model::Qwen3VLMessageEncoder enc2(tok, fx.vl.config(), fx.vision, fx.pre, lm, "vl tokenizer");
    const int s = lm.new_sequence();
    EXPECT_EQ(enc2.encode(s, segs), want);
    EXPECT_EQ(lm.queued_images(s), 2u);
    std::vector<model::LmStep> steps;
    std::vector<int> rows;
    for (const int id : want) {
        rows.push_back(static_cast<int>(steps.size()));
        steps.push_back({s, id});
    }
    const std::vector<float> got = lm.forward(steps, rows);
    EXPECT_EQ(lm.queued_images(s), 0u);
    model::ImageFeatures golden;
    golden.grid = {1, 4, 4};
    golden.embeds = floats2d(g0["embeds"]);
    for (const auto& d : g0["deepstack"]) golden.deepstack.push_back(floats2d(d));
    model::VlSequence ref = fx.vl.new_sequence();
    EXPECT_LT(max_abs(got, fx.vl.prefill(ref, want, std::vector<model::ImageFeatures>{golden, golden}, true)), 1e-4);
    EXPECT_EQ(lm.rope_delta(s), ref.rope_delta);
}

TEST(Qwen3VlEncoder, SpecialTokensAndBadInputsAreErrors) {
    REQUIRE_VL_FIXTURE();
    Fixture fx;
    RecordingQueue q;
    const auto error_of = [&](const model::BpeTokenizer& tok) -> std::string {
        try {
            model::Qwen3VLMessageEncoder enc(tok, fx.vl.config(), fx.vision, fx.pre, q, "tok.json");
        } catch (const model::ModelError& e) {
            return e.what();
        }
        return "";
    };
    const std::string moved = error_of(vl_tokenizer(289));
    EXPECT_NE(moved.find("tok.json"), std::string::npos) << moved;
    EXPECT_NE(moved.find("<|image_pad|> is id 289"), std::string::npos) << moved;
    EXPECT_NE(moved.find("image_token_id is 290"), std::string::npos) << moved;
    const std::string missing = error_of(vl_tokenizer(kImage, true));
    EXPECT_NE(missing.find("no <|vision_end|>"), std::string::npos) << missing;
    EXPECT_NE(missing.find("vision_end_token_id"), std::string::npos) << missing;
    model::ImageProcessorConfig other = fx.pre;
    other.patch_size = 14;
    const model::BpeTokenizer tok = vl_tokenizer();
    EXPECT_THROW(model::Qwen3VLMessageEncoder(tok, fx.vl.config(), fx.vision, other, q, "tok.json"), model::ModelError);

    model::Qwen3VLMessageEncoder enc(tok, fx.vl.config(), fx.vision, fx.pre, q, "tok.json");
    const auto img = fixture_image0();
    // A vision token written as text, or an image the preprocessor refuses: nothing queued.
    EXPECT_THROW(enc.encode(1, {model::Segment::of_image(img), model::Segment::of_text("<|vision_start|>")}),
                 model::ModelError);
    auto broken = std::make_shared<model::RgbImage>(*img);
    broken->rgb.pop_back();
    EXPECT_THROW(enc.encode(1, {model::Segment::of_image(img), model::Segment::of_image(broken)}), model::ModelError);
    EXPECT_TRUE(q.got.empty());
}

// ------------------------------------------------------------------ the CLI

namespace {

test::CliRun run_cli(const std::string& args) { return test::run_cli(args, "cadmate-rollout-vision-cli"); }

}  // namespace

#if CADMATE_HAVE_RENDER
TEST(RolloutCli, TinyQwen3VlVisionRolloutsScoreAsReward) {
    REQUIRE_VL_FIXTURE();
    const auto dir = model_test::temp_dir("rollout_vl_cli");
    const std::string tok = rollout_test::write_tokenizer(dir, vl_tokenizer_json());
    ASSERT_EQ(run_cli("synth --out " + (dir / "ds").string() + " --count 2 --parts 2-3 --seed 5").status, 0);
    // No --mode: a Qwen3-VL checkpoint runs in vision mode. 64-pixel views: 4 tokens an image.
    const std::string base = "rollout --model " + fixture_dir() + " --tokenizer " + tok + " --dataset " +
                             (dir / "ds").string() + " --samples 2 --max-new 10 --temperature 50 --size 64 --input-ids";
    rollout_test::SeededRollouts runs;
    ASSERT_NO_FATAL_FAILURE(rollout_test::run_seeded(run_cli, base, dir, " --device cpu", 4, runs));
    const Dataset& ds = runs.ds;
    const auto& lines = runs.lines;
    const model::BpeTokenizer bt = model::BpeTokenizer::from_file(tok);
    size_t later_turns = 0;
    for (size_t i = 0; i < lines.size(); ++i) {
        const json& j = lines[i];
        const Assembly* asm_ = ds.find(j["assembly"]);
        ASSERT_NE(asm_, nullptr);
        EXPECT_EQ(j["assembly"], ds.assemblies[i / 2].id);
        EXPECT_EQ(j["rollout"], i % 2);
        EXPECT_EQ(j["mode"], "cot");
        const size_t turns = j["turns"].size();
        EXPECT_GE(turns, 1u);
        EXPECT_LE(turns, asm_->movable_count() + 2);
        ASSERT_EQ(j["input_ids"].size(), turns);
        ASSERT_EQ(j["token_ids"].size(), turns);
        for (size_t t = 0; t < turns; ++t) {
            const auto ids = j["input_ids"][t].get<std::vector<int>>();
            // Turn 1: the reference and the initial state's three views; later: three views.
            EXPECT_EQ(image_runs(ids), std::vector<int>(t == 0 ? 4 : 3, 4)) << "line " << i << " turn " << t;
            EXPECT_LE(j["token_ids"][t].size(), 10u);
            const std::string text = bt.decode(ids);
            if (t == 0) {
                EXPECT_NE(text.find("Reference Image: <|vision_start|>"), std::string::npos);
                EXPECT_NE(text.find("Images of initial disassembled state: <|vision_start|>"), std::string::npos);
                for (const Part& p : asm_->parts)
                    EXPECT_NE(text.find("<|" + p.id + "|> " + model::format_pose(p.initial_pose)), std::string::npos);
            } else {
                EXPECT_NE(text.find("<|im_start|>user\nImages of current assembled state: <|vision_start|>"),
                          std::string::npos);
                ++later_turns;
            }
        }
    }
    EXPECT_GT(later_turns, 0u);  // the images of a later turn were appended to live sequences
    // `cadmate reward` on the file gives --score's rewards, byte for byte.
    std::vector<json> rewards;
    ASSERT_NO_FATAL_FAILURE(rollout_test::expect_reward_as_score(run_cli, dir, rewards));
    EXPECT_EQ(rewards.size(), 4u);
    fs::remove_all(dir);
}
#endif

TEST(RolloutCli, Qwen3VlTextModeAndRefusedFlags) {
    REQUIRE_VL_FIXTURE();
    const auto dir = model_test::temp_dir("rollout_vl_flags");
    const std::string tok = rollout_test::write_tokenizer(dir, vl_tokenizer_json());
    ASSERT_EQ(run_cli("synth --out " + (dir / "ds").string() + " --count 1 --parts 2-2 --seed 1").status, 0);
    const std::string base = "rollout --model " + fixture_dir() + " --dataset " + (dir / "ds").string() +
                             " --samples 1 --max-new 4 --max-turns 2 --greedy --out " + (dir / "o.jsonl").string();
    // Text mode on a Qwen3-VL checkpoint: poses, no images.
    ASSERT_EQ(run_cli(base + " --tokenizer " + tok + " --mode text --input-ids").status, 0);
    const auto lines = test::json_lines(model::read_text_file((dir / "o.jsonl").string()));
    ASSERT_EQ(lines.size(), 1u);
    ASSERT_EQ(lines[0]["input_ids"].size(), 2u);
    for (const auto& in : lines[0]["input_ids"]) EXPECT_TRUE(image_runs(in.get<std::vector<int>>()).empty());
    const std::string second = vl_tokenizer().decode(lines[0]["input_ids"][1].get<std::vector<int>>());
    EXPECT_NE(second.find("Current 6-DoF pose:"), std::string::npos) << second;
    // Sizes off the 32-pixel grid are usage errors; --device cuda without a GPU and a
    // tokenizer whose special ids disagree with config.json are runtime errors.
    EXPECT_EQ(run_cli(base + " --tokenizer " + tok + " --mode vision --size 48").status, 2);
    EXPECT_EQ(run_cli(base + " --tokenizer " + tok + " --mode vision --size 100").status, 2);
    if (cadmate::cuda_gpus() == 0) EXPECT_EQ(run_cli(base + " --tokenizer " + tok + " --device cuda").status, 1);
#if CADMATE_HAVE_RENDER
    const std::string bad_tok = (dir / "bad.json").string();
    model_test::write_file(bad_tok, vl_tokenizer_json(289));
    EXPECT_EQ(run_cli(base + " --tokenizer " + bad_tok + " --size 64").status, 1);
#endif
    fs::remove_all(dir);
}
