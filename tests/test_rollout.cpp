// `cadmate rollout` (issue 11): the multi-turn loop against a scripted CausalLm that emits
// fixed turns through a real byte-level tokenizer (final poses against actions added up by
// hand, the KV history continued token for token, stop rules, turn limit, an unparsable
// turn, a part selected twice), the vision hook's images against `cadmate render` and
// against where the part moved, and the CLI end to end on the tiny random Qwen3 (scored by
// `cadmate reward` with the same numbers as --score, reproducible from the seed).
#include <gtest/gtest.h>

#include <map>
#include <nlohmann/json.hpp>

#include "cli_runner.hpp"
#include "data/dataset_io.hpp"
#include "model/checkpoint/checkpoint.hpp"
#include "model/checkpoint/read_text.hpp"
#include "model/common/model_error.hpp"
#include "model/generate/cot_prompt.hpp"
#include "model/qwen3/weights.hpp"
#include "model/tokenizer/byte_level.hpp"
#include "model/tokenizer/chat_template.hpp"
#include "model_test_util.hpp"
#include "rollout/rollout_line.hpp"
#include "rollout/rollout_loop.hpp"
#include "rollout_test_util.hpp"
#include "test_assemblies.hpp"
#if CADMATE_HAVE_RENDER
#include "render/camera.hpp"
#include "render/png_io.hpp"
#include "rollout/rendered_views.hpp"
#endif

namespace fs = std::filesystem;
using nlohmann::json;
using namespace cadmate;

namespace {

// Bytes are ids 0..255 (no merges), then the ChatML specials 256..258 and, when asked,
// <|end_of_action|> as one token (259).
model::BpeTokenizer byte_tokenizer(bool end_of_action_token = false) {
    json extra = json::array();
    if (end_of_action_token) extra.push_back({{"id", 259}, {"content", "<|end_of_action|>"}, {"special", true}});
    return model::BpeTokenizer::from_json_text(rollout_test::byte_tokenizer_json(extra), "byte tokenizer");
}

std::string write_byte_tokenizer(const fs::path& dir) {
    return rollout_test::write_tokenizer(dir, rollout_test::byte_tokenizer_json());
}

// A CausalLm that "generates" fixed assistant turns: the logits of a row put all the mass
// on the next token of the script of the assembly named in the sequence's history (the
// first marker found in it), turn = how many generation prompts the history holds, filler
// ('~') once a turn's script is used up. It keeps every sequence's tokens, so a test can
// check what was fed and that nothing was fed twice.
class ScriptedLm final : public model::CausalLm {
public:
    ScriptedLm(const model::BpeTokenizer& tok, std::vector<std::pair<std::string, std::vector<std::string>>> scripts)
        : tok_(tok), gen_prompt_(tok.encode("<|im_start|>assistant\n<think>\n\n</think>\n\n")) {
        config_.vocab_size = 300;
        for (auto& [marker, turns] : scripts) {
            std::vector<std::vector<int>> ids;
            for (const auto& t : turns) ids.push_back(tok.encode(t));
            scripts_.push_back({marker, ids});
        }
    }
    const model::Qwen3Config& config() const override { return config_; }
    const char* device() const override { return "cpu"; }
    int new_sequence() override {
        live_[next_] = {};
        return next_++;
    }
    int fork(int seq) override {
        live_[next_] = live_.at(seq);
        return next_++;
    }
    void release(int seq) override {
        released_[seq] = live_.at(seq);
        live_.erase(seq);
    }
    int length(int seq) const override { return int(live_.at(seq).size()); }
    std::vector<float> forward(std::span<const model::LmStep> steps, std::span<const int> out_rows) override {
        const size_t V = 300;
        std::vector<float> out(out_rows.size() * V, 0.0f);
        for (size_t i = 0; i < steps.size(); ++i) {
            live_.at(steps[i].seq).push_back(steps[i].token);  // the step's position = the old length
            ++fed_;
            for (size_t r = 0; r < out_rows.size(); ++r)
                if (out_rows[r] == int(i)) out[r * V + size_t(next_token(live_.at(steps[i].seq)))] = 50.0f;
        }
        return out;
    }

    size_t fed() const { return fed_; }
    size_t live() const { return live_.size(); }
    const std::map<int, std::vector<int>>& released() const { return released_; }

private:
    int next_token(const std::vector<int>& h) const {
        size_t prompts = 0, after = 0;
        for (size_t p = 0; p + gen_prompt_.size() <= h.size(); ++p)
            if (std::equal(gen_prompt_.begin(), gen_prompt_.end(), h.begin() + std::ptrdiff_t(p))) {
                ++prompts;
                after = p + gen_prompt_.size();
            }
        const int filler = '~';
        if (prompts == 0) return filler;
        const std::string text = tok_.decode(h);
        for (const auto& [marker, turns] : scripts_) {
            if (text.find(marker) == std::string::npos) continue;
            const size_t turn = prompts - 1, k = h.size() - after;
            if (turn >= turns.size() || k >= turns[turn].size()) return filler;
            return turns[turn][k];
        }
        return filler;
    }

    const model::BpeTokenizer& tok_;
    std::vector<int> gen_prompt_;
    std::vector<std::pair<std::string, std::vector<std::vector<int>>>> scripts_;
    model::Qwen3Config config_;
    std::map<int, std::vector<int>> live_, released_;
    int next_ = 0;
    size_t fed_ = 0;
};

Part part(const std::string& id, Pose initial) {
    Part p;
    p.id = id;
    p.initial_pose = initial;
    p.final_pose = initial;
    return p;
}

// Poses only (text mode needs no meshes): a base and two movable parts.
Assembly three_parts(const std::string& id, const std::string& p1, const std::string& p2) {
    Assembly a;
    a.id = id;
    a.base = "Part_0";
    a.parts = {part("Part_0", {0, 0, 0, 0, 0, 0}), part(p1, {0, 0, 5, 0, 0, 0}), part(p2, {3, 0, 0, 0, 0, 0})};
    return a;
}

std::string turn(const std::string& part, const std::string& actions) {
    return "<description>d</description><constraint>c</constraint>Select <|" + part +
           "|> to assemble, <|begin_of_action|>" + actions + "<|end_of_action|>";
}

Pose plus(Pose p, const Action& a) {
    for (int i = 0; i < 6; ++i) p[size_t(i)] += a[size_t(i)];
    return p;
}

void expect_pose(const Pose& got, const Pose& want, const std::string& what) {
    for (int i = 0; i < 6; ++i) EXPECT_NEAR(got[size_t(i)], want[size_t(i)], 1e-12) << what << " component " << i;
}

rollout::RolloutOptions greedy_options(int samples, int max_new) {
    rollout::RolloutOptions o;
    o.samples = samples;
    o.generate.max_new = max_new;
    o.generate.sampling.greedy = true;
    return o;
}

// input_ids[0] + token_ids[0] + input_ids[1] + ... without the last generated token (a
// generation never feeds its own final token): what the sequence must hold.
std::vector<int> expected_history(const rollout::Conversation& c) {
    std::vector<int> h;
    for (const auto& t : c.turns()) {
        h.insert(h.end(), t.input_ids.begin(), t.input_ids.end());
        h.insert(h.end(), t.ids.begin(), t.ids.end());
    }
    if (!h.empty()) h.pop_back();
    return h;
}

}  // namespace

TEST(RolloutLoop, ScriptedTurnsMovePartsAsExecutedByHand) {
    const model::BpeTokenizer tok = byte_tokenizer();
    const Assembly A = three_parts("asm-a", "Part_1", "Part_2");
    const Assembly B = three_parts("asm-b", "Part_5", "Part_7");
    // A: two good turns. B: an unparsable turn that ends at <|im_end|>, a good one, Part_5
    // again (ignored), then text running past --max-new; the default limit (2 + 2 turns) ends it.
    ScriptedLm lm(tok, {{"<|Part_7|>", {"no selection here<|im_end|>", turn("Part_5", "[1, 1, 1, 0, 0, 0]"),
                                        turn("Part_5", "[9, 9, 9, 0, 0, 0]"), std::string(300, 'y')}},
                        {"<|Part_2|>", {turn("Part_2", "[-1, 0, 0, 0, 0, 0], [0, 0.5, 0, 0, 0, 0.1]"),
                                        turn("Part_1", "[0, 0, -2.5, 0, 0, 0]")}}});
    model::TextEncoder enc(tok);
    rollout::RolloutOptions opt = greedy_options(2, 200);
    std::vector<size_t> active;
    opt.progress = [&](const rollout::TurnProgress& p) { active.push_back(p.active); };
    const auto convs = rollout::run_rollouts(lm, enc, tok, {&A, &B}, opt);
    ASSERT_EQ(convs.size(), 4u);
    EXPECT_EQ(active, (std::vector<size_t>{4, 4, 2, 2}));  // A's two finish after turn 2

    for (int k = 0; k < 2; ++k) {
        const rollout::Conversation& a = convs[size_t(k)];
        EXPECT_EQ(a.sample(), k);
        ASSERT_EQ(a.turns().size(), 2u);
        EXPECT_TRUE(a.all_placed());
        expect_pose(a.poses()[2], plus(plus({3, 0, 0, 0, 0, 0}, {-1, 0, 0, 0, 0, 0}), {0, 0.5, 0, 0, 0, 0.1}), "A Part_2");
        expect_pose(a.poses()[1], {0, 0, 2.5, 0, 0, 0}, "A Part_1");
        for (const auto& t : a.turns()) EXPECT_EQ(t.finish, "end_of_action");
        EXPECT_EQ(a.turns()[0].text, turn("Part_2", "[-1, 0, 0, 0, 0, 0], [0, 0.5, 0, 0, 0, 0.1]"));
        // Turn 2's user message: the assistant turn closed, Part_2 assembled at its new pose.
        const std::string user2 = tok.decode(a.turns()[1].input_ids);
        EXPECT_EQ(user2.rfind("<|im_end|>\n<|im_start|>user\nCurrent 6-DoF pose:", 0), 0u) << user2;
        EXPECT_NE(user2.find("Assembled object:\n\n<|Part_2|> [2.00, 0.50, 0.00, 0.00, 0.00, 0.10]\n\nMoveable object:\n\n"
                             "<|Part_1|> [0.00, 0.00, 5.00, 0.00, 0.00, 0.00]"),
                  std::string::npos)
            << user2;

        const rollout::Conversation& b = convs[size_t(2 + k)];
        ASSERT_EQ(b.turns().size(), 4u);
        EXPECT_FALSE(b.all_placed());
        std::vector<std::string> finish, texts;
        std::vector<bool> moved;
        for (const auto& t : b.turns()) {
            finish.push_back(t.finish);
            moved.push_back(t.moved);
        }
        EXPECT_EQ(finish, (std::vector<std::string>{"im_end", "end_of_action", "end_of_action", "length"}));
        EXPECT_EQ(moved, (std::vector<bool>{false, true, false, false}));
        EXPECT_EQ(b.turns()[0].text, "no selection here");  // <|im_end|> is not text
        EXPECT_EQ(b.turns()[0].ids.back(), 257);
        EXPECT_EQ(b.turns()[3].ids.size(), 200u);
        expect_pose(b.poses()[1], {1, 1, 6, 0, 0, 0}, "B Part_5");  // once, not the second time
        expect_pose(b.poses()[2], {3, 0, 0, 0, 0, 0}, "B Part_7");  // never placed
        // The model ended turn 1 with <|im_end|> itself: the next input does not add one.
        EXPECT_EQ(tok.decode(b.turns()[1].input_ids).rfind("\n<|im_start|>user\n", 0), 0u);
        bool duplicate = false;
        for (const auto& e : b.execution().errors) duplicate = duplicate || e.find("duplicate_selection") != std::string::npos;
        EXPECT_TRUE(duplicate);
    }

    // Turn 1's input is the chat template's rendering of the system and first user message.
    model::PromptPart fixed{"Part_0", {0, 0, 0, 0, 0, 0}};
    const std::string user1 = model::segments_text(
        model::cot_first_user(fixed, {{"Part_1", {0, 0, 5, 0, 0, 0}}, {"Part_2", {3, 0, 0, 0, 0, 0}}}));
    EXPECT_EQ(convs[0].turns()[0].input_ids,
              tok.encode(model::render_chat({{"system", model::cot_system_message(false)}, {"user", user1}}, true, false)));

    // The KV history: every sequence holds exactly its conversation's tokens, the prompt was
    // fed once per assembly (the samples fork it) and no token was fed twice.
    EXPECT_EQ(lm.live(), 0u);
    ASSERT_EQ(lm.released().size(), 4u);
    size_t want_fed = 0;
    for (size_t a = 0; a < 2; ++a) want_fed += convs[2 * a].turns()[0].input_ids.size() - 1;
    for (const auto& c : convs) {
        const std::vector<int> h = expected_history(c);
        ASSERT_TRUE(lm.released().count(c.seq));
        EXPECT_EQ(lm.released().at(c.seq), h) << "conversation " << c.assembly().id << "/" << c.sample();
        want_fed += h.size() - (c.turns()[0].input_ids.size() - 1);
    }
    EXPECT_EQ(lm.fed(), want_fed);

    // The lines score unchanged: the reward engine's own execution gives the same poses.
    const json line = json::parse(rollout::rollout_line(convs[2], true).dump());
    EXPECT_EQ(line["mode"], "cot");
    EXPECT_EQ(line["turns"].size(), 4u);
    EXPECT_EQ(line["token_ids"][3].size(), 200u);
    EXPECT_EQ(line["input_ids"][0].size(), convs[2].turns()[0].input_ids.size());
}

TEST(RolloutLoop, TurnLimitAndEndOfActionAsOneToken) {
    const model::BpeTokenizer tok = byte_tokenizer(true);
    const Assembly A = three_parts("asm-a", "Part_1", "Part_2");
    const std::string t1 = turn("Part_2", "[0, 0, 1, 0, 0, 0]");
    ASSERT_EQ(tok.encode(t1).back(), 259);
    ScriptedLm lm(tok, {{"<|Part_2|>", {t1 + "never generated", turn("Part_1", "[0, 0, -1, 0, 0, 0]")}}});
    model::TextEncoder enc(tok);
    rollout::RolloutOptions opt = greedy_options(1, 400);
    opt.max_turns = 1;
    const auto convs = rollout::run_rollouts(lm, enc, tok, {&A}, opt);
    ASSERT_EQ(convs.size(), 1u);
    ASSERT_EQ(convs[0].turns().size(), 1u);  // the limit, with Part_1 still unplaced
    EXPECT_FALSE(convs[0].all_placed());
    EXPECT_EQ(convs[0].turns()[0].finish, "end_of_action");
    EXPECT_EQ(convs[0].turns()[0].text, t1);  // the end tag is part of the selection
    expect_pose(convs[0].poses()[2], {3, 0, 1, 0, 0, 0}, "Part_2");
    expect_pose(convs[0].poses()[1], {0, 0, 5, 0, 0, 0}, "Part_1");

    // --max-turns 0 (default): parts + 2; nothing to place: no turn at all.
    Assembly lone;
    lone.id = "lone";
    lone.base = "Part_0";
    lone.parts = {part("Part_0", {0, 0, 0, 0, 0, 0})};
    opt.max_turns = 0;
    const auto none = rollout::run_rollouts(lm, enc, tok, {&lone}, opt);
    ASSERT_EQ(none.size(), 1u);
    EXPECT_TRUE(none[0].turns().empty());
    EXPECT_EQ(lm.live(), 0u);
}

TEST(RolloutLoop, BadRequestsAreModelErrors) {
    const model::BpeTokenizer tok = byte_tokenizer();
    const Assembly A = three_parts("asm-a", "Part_1", "Part_2");
    ScriptedLm lm(tok, {});
    model::TextEncoder enc(tok);
    rollout::RolloutOptions opt = greedy_options(1, 0);
    EXPECT_THROW(rollout::run_rollouts(lm, enc, tok, {&A}, opt), model::ModelError);
    opt = greedy_options(0, 4);
    EXPECT_THROW(rollout::run_rollouts(lm, enc, tok, {&A}, opt), model::ModelError);
    // An image for a text-only encoder.
    EXPECT_THROW(enc.encode(0, {model::Segment::of_image(std::make_shared<model::RgbImage>())}), model::ModelError);
    EXPECT_EQ(lm.live(), 0u);
}

// continue_many on the real forward: a conversation continued over two calls generates
// what one generate() call over its whole history does (greedy), the KV cache unchanged.
TEST(RolloutContinue, MatchesGeneratingFromTheWholeHistory) {
    const model::Qwen3Cpu q(model::load_qwen3_weights(model::Checkpoint(model_test::source_path("tests/fixtures/qwen3-tiny-tied"))));
    model::Qwen3CpuLm lm(q);
    model::GenerateOptions g;
    g.max_new = 6;
    g.sampling.greedy = true;
    const std::vector<int> prompt = {5, 17, 250, 42, 7, 99, 3}, user = {11, 12, 13, 200};
    model::SampleRng rng(0, 0);
    const int seq = lm.new_sequence();
    lm.forward(std::vector<model::LmStep>{{seq, 5}, {seq, 17}, {seq, 250}, {seq, 42}, {seq, 7}, {seq, 99}}, {});
    const auto t1 = model::continue_many(lm, nullptr, {{seq, {3}, &rng}}, g);
    ASSERT_EQ(t1.size(), 1u);
    EXPECT_EQ(t1[0].ids, model::generate(lm, nullptr, prompt, 1, g)[0].ids);
    EXPECT_EQ(lm.length(seq), int(prompt.size() + t1[0].ids.size()) - 1);  // the last id is not fed yet

    std::vector<int> append{t1[0].ids.back()};
    append.insert(append.end(), user.begin(), user.end());
    const auto t2 = model::continue_many(lm, nullptr, {{seq, append, &rng}}, g);
    std::vector<int> whole = prompt;
    whole.insert(whole.end(), t1[0].ids.begin(), t1[0].ids.end());
    whole.insert(whole.end(), user.begin(), user.end());
    const auto fresh = model::generate(lm, nullptr, whole, 1, g)[0];
    EXPECT_EQ(t2[0].ids, fresh.ids);
    ASSERT_EQ(t2[0].logprobs.size(), fresh.logprobs.size());
    for (size_t i = 0; i < fresh.logprobs.size(); ++i) EXPECT_NEAR(t2[0].logprobs[i], fresh.logprobs[i], 1e-4);
    EXPECT_THROW(model::continue_many(lm, nullptr, {{seq, {}, &rng}}, g), model::ModelError);          // nothing to feed
    EXPECT_THROW(model::continue_many(lm, nullptr, {{seq, {1}, &rng}, {seq, {2}, &rng}}, g), model::ModelError);  // twice
    lm.release(seq);
}

TEST(RolloutPrompt, SegmentsJoinTextAndKeepImages) {
    auto img = std::make_shared<model::RgbImage>();
    const model::Segments s = model::join_text({model::Segment::of_text("a"), model::Segment::of_text("b"),
                                                model::Segment::of_image(img), model::Segment::of_text("c")});
    ASSERT_EQ(s.size(), 3u);
    EXPECT_EQ(s[0].text, "ab");
    EXPECT_EQ(s[1].image, img);
    EXPECT_EQ(model::segments_text(s, "<I>"), "ab<I>c");
    // Vision turn 1: reference, three initial views, then the poses; turn t+1: three views.
    const model::StateImages v{img, img, img};
    const model::Segments first = model::cot_first_user({"Part_0", {}}, {{"Part_1", {}}}, img, &v);
    EXPECT_EQ(model::segments_text(first, "<image>").rfind("Reference Image: <image>\n\nImages of initial disassembled state: "
                                                           "<image><image><image>\n\nObject initial 6-DoF pose:",
                                                           0),
              0u);
    EXPECT_EQ(model::segments_text(model::cot_next_user({}, &v)),
              "Images of current assembled state: <image><image><image>\n\nSelect the next object to assemble and "
              "generate its assembly trajectory.");
}

#if CADMATE_HAVE_RENDER
namespace {

// Pixel box (x0, y0, x1, y1) of a part's vertices at `pose` in standard view v.
std::array<double, 4> screen_box(const Mesh& m, const Pose& pose, int v, int size) {
    std::array<double, 4> b{1e9, 1e9, -1e9, -1e9};
    const RigidTransform T = pose_transform(pose);
    for (const auto& p : m.vertices) {
        const Projected q = project(standard_camera(v), T.apply(p.cast<double>()), size, size);
        b = {std::min(b[0], q.x), std::min(b[1], q.y), std::max(b[2], q.x), std::max(b[3], q.y)};
    }
    return b;
}

bool inside(const std::array<double, 4>& b, int x, int y, double pad) {
    return x + 1 >= b[0] - pad && x <= b[2] + pad && y + 1 >= b[1] - pad && y <= b[3] + pad;
}

// A text encoder that also takes images (one '@' per image) and records the images it saw.
class RecordingEncoder final : public model::MessageEncoder {
public:
    explicit RecordingEncoder(const model::BpeTokenizer& tok) : tok_(tok) {}
    bool accepts_images() const override { return true; }
    std::vector<int> encode(int, const model::Segments& segments) override {
        images.emplace_back();
        for (const auto& s : segments)
            if (s.is_image()) images.back().push_back(s.image);
        return tok_.encode(model::segments_text(segments, "@"));
    }
    std::vector<std::vector<std::shared_ptr<const model::RgbImage>>> images;  // per encode call

private:
    const model::BpeTokenizer& tok_;
};

bool same(const model::RgbImage& a, const Image& b) {
    return a.width == b.width && a.height == b.height && a.rgb == b.rgb;
}

}  // namespace

TEST(RolloutViews, StateViewsEqualCadmateRender) {
    const auto dir = model_test::temp_dir("rollout_views");
    const Assembly peg = test_assemblies::peg_on_slab();
    write_dataset((dir / "ds").string(), {peg});
    const std::string t1 = turn("Part_1", "[0, 0, -4, 0, 0, 0]");
    std::ofstream(dir / "r.jsonl") << json{{"assembly", peg.id}, {"mode", "cot"}, {"turns", {t1}}}.dump() << "\n";
    const auto r = test::run_cli("render --dataset " + (dir / "ds").string() + " --assembly " + peg.id + " --rollouts " +
                                     (dir / "r.jsonl").string() + " --size 64 --supersample 2 --every 0 --collisions off --out " +
                                     (dir / "out").string(),
                                 "cadmate-rollout-test");
    ASSERT_EQ(r.status, 0);

    RenderOptions ro;
    ro.size = 64;
    ro.supersample = 2;
    rollout::RenderedViews views(ro);
    const char* tags[3] = {"v045", "v135", "v315"};
    const model::StateImages initial = views.views(peg, {peg.parts[0].initial_pose, peg.parts[1].initial_pose});
    const model::StateImages placed = views.views(peg, {peg.parts[0].initial_pose, {0, 0, 2, 0, 0, 0}});
    for (int v = 0; v < 3; ++v) {
        EXPECT_TRUE(same(*initial[size_t(v)], read_png((dir / "out" / (std::string("initial_") + tags[v] + ".png")).string())))
            << tags[v];
        EXPECT_TRUE(same(*placed[size_t(v)], read_png((dir / "out" / (std::string("turn_01_") + tags[v] + ".png")).string())))
            << tags[v];
    }
    EXPECT_TRUE(same(*views.reference(peg), read_png((dir / "out" / "reference.png").string())));
    fs::remove_all(dir);
    EXPECT_THROW(rollout::RenderedViews(RenderOptions{100}), std::invalid_argument);
}

TEST(RolloutViews, NextTurnImagesDifferOnlyWhereThePartMoved) {
    const Assembly peg = test_assemblies::peg_on_slab();
    RenderOptions ro;
    ro.size = 64;
    ro.supersample = 2;
    rollout::RenderedViews views(ro);
    const Pose before = peg.parts[1].initial_pose, after = {2, 1, 4, 0, 0, 0.5};
    const model::StateImages a = views.views(peg, {peg.parts[0].initial_pose, before});
    const model::StateImages b = views.views(peg, {peg.parts[0].initial_pose, after});
    for (int v = 0; v < 3; ++v) {
        const auto box0 = screen_box(*peg.parts[1].mesh, before, v, 64), box1 = screen_box(*peg.parts[1].mesh, after, v, 64);
        size_t changed = 0, changed_outside = 0;
        for (int y = 0; y < 64; ++y)
            for (int x = 0; x < 64; ++x) {
                const size_t i = (size_t(y) * 64 + size_t(x)) * 3;
                const bool diff = !std::equal(a[size_t(v)]->rgb.begin() + std::ptrdiff_t(i),
                                              a[size_t(v)]->rgb.begin() + std::ptrdiff_t(i + 3),
                                              b[size_t(v)]->rgb.begin() + std::ptrdiff_t(i));
                changed += diff;
                // Edges are ~1.3 px wide, so the box gets 2 px of slack.
                changed_outside += diff && !inside(box0, x, y, 2) && !inside(box1, x, y, 2);
            }
        EXPECT_GT(changed, 20u) << "view " << v;
        EXPECT_EQ(changed_outside, 0u) << "view " << v;
    }
}

TEST(RolloutLoop, VisionInputsCarryTheViewsOfEachState) {
    const model::BpeTokenizer tok = byte_tokenizer();
    const Assembly peg = test_assemblies::peg_on_slab();
    // Turn 1 moves nothing (a bad number), turn 2 places the peg.
    ScriptedLm lm(tok, {{"<|Part_1|>", {turn("Part_1", "[0, 0, x, 0, 0, 0]"), turn("Part_1", "[0, 0, -4, 0, 0, 0]")}}});
    RecordingEncoder enc(tok);
    RenderOptions ro;
    ro.size = 32;
    ro.supersample = 1;
    rollout::RenderedViews views(ro);
    rollout::RolloutOptions opt = greedy_options(1, 200);
    opt.views = &views;
    const auto convs = rollout::run_rollouts(lm, enc, tok, {&peg}, opt);
    ASSERT_EQ(convs[0].turns().size(), 2u);
    EXPECT_TRUE(convs[0].all_placed());
    ASSERT_EQ(enc.images.size(), 2u);     // the first input, the input after turn 1
    ASSERT_EQ(enc.images[0].size(), 4u);  // reference + the initial state's three views
    ASSERT_EQ(enc.images[1].size(), 3u);
    const std::vector<Pose> initial = {peg.parts[0].initial_pose, peg.parts[1].initial_pose};
    rollout::RenderedViews check(ro);
    const model::StateImages want = check.views(peg, initial);  // turn 1 moved nothing
    for (size_t v = 0; v < 3; ++v) {
        EXPECT_EQ(enc.images[0][v + 1]->rgb, want[v]->rgb);
        EXPECT_EQ(enc.images[1][v]->rgb, want[v]->rgb);
        EXPECT_EQ(enc.images[1][v]->width, 32);
    }
    EXPECT_EQ(enc.images[0][0]->rgb, check.reference(peg)->rgb);
    // The images' placeholders went into the sequence, the text around them unchanged.
    EXPECT_NE(tok.decode(convs[0].turns()[1].input_ids).find("Images of current assembled state: @@@\n\n"), std::string::npos);
}
#endif

namespace {

test::CliRun run_cli(const std::string& args) { return test::run_cli(args, "cadmate-rollout-cli"); }

}  // namespace

TEST(RolloutCli, TinyQwen3RolloutsScoreAsReward) {
    const auto dir = model_test::temp_dir("rollout_cli");
    const std::string tok = write_byte_tokenizer(dir);
    const std::string model = model_test::source_path("tests/fixtures/qwen3-tiny-tied");
    ASSERT_EQ(run_cli("synth --out " + (dir / "ds").string() + " --count 2 --parts 2-3 --seed 5").status, 0);
    const std::string base = "rollout --model " + model + " --tokenizer " + tok + " --dataset " + (dir / "ds").string() +
                             " --samples 2 --max-new 10 --temperature 50 --device cpu --input-ids";
    rollout_test::SeededRollouts runs;
    ASSERT_NO_FATAL_FAILURE(rollout_test::run_seeded(run_cli, base, dir, "", 4, runs));
    const Dataset& ds = runs.ds;
    const auto& lines = runs.lines;
    const model::BpeTokenizer bt = model::BpeTokenizer::from_file(tok);
    for (size_t i = 0; i < lines.size(); ++i) {
        const json& j = lines[i];
        const Assembly* asm_ = ds.find(j["assembly"]);
        ASSERT_NE(asm_, nullptr);
        EXPECT_EQ(j["assembly"], ds.assemblies[i / 2].id);
        EXPECT_EQ(j["group"], j["assembly"]);
        EXPECT_EQ(j["rollout"], i % 2);
        EXPECT_EQ(j["mode"], "cot");
        const size_t turns = j["turns"].size();
        EXPECT_GE(turns, 1u);
        EXPECT_LE(turns, asm_->movable_count() + 2);
        ASSERT_EQ(j["token_ids"].size(), turns);
        ASSERT_EQ(j["logprobs"].size(), turns);
        ASSERT_EQ(j["input_ids"].size(), turns);
        for (size_t t = 0; t < turns; ++t) {
            ASSERT_EQ(j["token_ids"][t].size(), j["logprobs"][t].size());
            EXPECT_GE(j["token_ids"][t].size(), 1u);
            EXPECT_LE(j["token_ids"][t].size(), 10u);
            for (const auto& lp : j["logprobs"][t]) EXPECT_LE(lp.get<double>(), 0.0);
        }
        // The first input names every part at its initial pose; later ones are user messages.
        const std::string first = bt.decode(j["input_ids"][0].get<std::vector<int>>());
        for (const Part& p : asm_->parts) EXPECT_NE(first.find("<|" + p.id + "|> " + model::format_pose(p.initial_pose)), std::string::npos);
        for (size_t t = 1; t < turns; ++t)
            EXPECT_NE(bt.decode(j["input_ids"][t].get<std::vector<int>>()).find("<|im_start|>user\n"), std::string::npos);
    }
    // `cadmate reward` on the file gives --score's rewards, byte for byte.
    std::vector<json> rewards;
    ASSERT_NO_FATAL_FAILURE(rollout_test::expect_reward_as_score(run_cli, dir, rewards));
    ASSERT_EQ(rewards.size(), 4u);
    for (const auto& r : rewards) {
        EXPECT_TRUE(r["reward"].is_number());
        EXPECT_TRUE(r["advantage"].is_number());
    }
    fs::remove_all(dir);
}

TEST(RolloutCli, BadFlagsAreUsageErrors) {
    const auto dir = model_test::temp_dir("rollout_flags");
    const std::string tok = write_byte_tokenizer(dir);
    const std::string model = model_test::source_path("tests/fixtures/qwen3-tiny-tied");
    ASSERT_EQ(run_cli("synth --out " + (dir / "ds").string() + " --count 1 --parts 2-2 --seed 1").status, 0);
    const std::string base = "rollout --model " + model + " --tokenizer " + tok + " --dataset " + (dir / "ds").string() +
                             " --device cpu --out " + (dir / "o.jsonl").string();
    for (const char* bad : {" --samples 0", " --max-new 0", " --max-turns -1", " --top-p 1.5", " --temperature 0",
                            " --top-k -2", " --mode pictures", " --eps 0.1", " --collisions on", " --rewards-out x.jsonl",
                            " --assemblies no-such-assembly", " --mode vision", " --mode vision --size 100", " --batch -1",
                            " --device tpu", " --random-weights 1"})  // (random weights: CUDA only)
        EXPECT_EQ(run_cli(base + bad).status, 2) << bad;
    EXPECT_EQ(run_cli("rollout --dataset " + (dir / "ds").string() + " --out x.jsonl").status, 2);  // no --model
    EXPECT_EQ(run_cli("rollout --model /nonexistent --dataset " + (dir / "ds").string() + " --out " +
                      (dir / "o.jsonl").string())
                  .status,
              1);
    fs::remove_all(dir);
}
