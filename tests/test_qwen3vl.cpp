// Qwen3-VL text side on the CPU (issue 11): config.json parsing, the image placeholders and
// MRoPE positions (hand-worked prompts), interleaved MRoPE against a float64 rotation, the
// forward's new row kinds against closed forms on a random tiny model (MRoPE with equal
// positions is RoPE, a zero DeepStack and the token's own embedding change nothing, RoPE
// positions shifted by a constant keep the logits), and transformers' golden fixture
// (tests/fixtures/qwen3vl-tiny from scripts/make_qwen3vl_fixture.py): position ids and
// rope_delta exactly, logits of every case to 1e-4 with the golden vision outputs, the
// greedy 8 tokens through generate().
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <random>

#include "model/checkpoint/qwen3vl_config.hpp"
#include "model/checkpoint/read_text.hpp"
#include "model/common/model_error.hpp"
#include "model/generate/generate.hpp"
#include "model/qwen3/kernels.hpp"
#include "model/vl/mrope_positions.hpp"
#include "model/vl/qwen3vl_lm.hpp"
#include "model_test_util.hpp"
#include "vl_test_util.hpp"

using namespace cadmate::model;
using nlohmann::json;

namespace {

// A config as transformers 5 writes it (the golden fixture's shape).
json good_config() {
    return json::parse(R"({
      "architectures": ["Qwen3VLForConditionalGeneration"], "model_type": "qwen3_vl",
      "image_token_id": 290, "video_token_id": 291, "vision_start_token_id": 292, "vision_end_token_id": 293,
      "tie_word_embeddings": false,
      "text_config": {"model_type": "qwen3_vl_text", "hidden_size": 64, "intermediate_size": 128,
        "num_hidden_layers": 3, "num_attention_heads": 4, "num_key_value_heads": 2, "head_dim": 16,
        "rms_norm_eps": 1e-6, "vocab_size": 300, "max_position_embeddings": 1024, "hidden_act": "silu",
        "tie_word_embeddings": false,
        "rope_parameters": {"rope_type": "default", "mrope_section": [4, 2, 2], "mrope_interleaved": true,
                            "rope_theta": 5000000.0}},
      "vision_config": {"depth": 3, "hidden_size": 32, "hidden_act": "gelu_pytorch_tanh", "intermediate_size": 64,
        "num_heads": 2, "in_channels": 3, "patch_size": 16, "spatial_merge_size": 2, "temporal_patch_size": 2,
        "out_hidden_size": 64, "num_position_embeddings": 16, "deepstack_visual_indexes": [0, 1]}
    })");
}

// The ModelError message of parsing `j`, or "" when it parses.
std::string parse_error(const json& j) {
    try {
        parse_qwen3vl_config(j.dump(), "cfg.json");
    } catch (const ModelError& e) {
        return e.what();
    }
    return "";
}

const VisionTokenIds kTok{90, 91, 92, 93, 2};  // image, video, vision_start, vision_end, merge

// A random tiny text model: hidden 16, 2 heads of 8, 1 kv head, 2 layers, vocab 40, biases.
Qwen3Weights random_weights(std::vector<int> mrope_section, std::uint32_t seed = 5) {
    Qwen3Config c;
    c.hidden_size = 16;
    c.intermediate_size = 24;
    c.num_hidden_layers = 2;
    c.num_attention_heads = 2;
    c.num_key_value_heads = 1;
    c.head_dim = 8;
    c.vocab_size = 40;
    c.rope_theta = 10000.0;
    c.mrope_section = std::move(mrope_section);
    std::mt19937 rng(seed);
    std::normal_distribution<float> nd(0.0f, 1.0f);
    const auto fill = [&](std::size_t n, float scale, float offset = 0.0f) {
        std::vector<float> v(n);
        for (auto& x : v) x = offset + scale * nd(rng);
        return v;
    };
    Qwen3Weights w;
    w.config = c;
    const std::size_t H = 16, I = 24, V = 40, D = 8, QD = 16, KD = 8;
    w.embed = fill(V * H, 0.5f);
    w.final_norm = fill(H, 0.1f, 1.0f);
    w.lm_head = fill(V * H, 0.25f);
    for (int l = 0; l < c.num_hidden_layers; ++l) {
        Qwen3LayerWeights L;
        L.input_norm = fill(H, 0.1f, 1.0f);
        L.post_norm = fill(H, 0.1f, 1.0f);
        L.q_proj = fill(QD * H, 0.25f);
        L.k_proj = fill(KD * H, 0.25f);
        L.v_proj = fill(KD * H, 0.25f);
        L.o_proj = fill(H * QD, 0.25f);
        L.q_bias = fill(QD, 0.1f);
        L.k_bias = fill(KD, 0.1f);
        L.v_bias = fill(KD, 0.1f);
        L.q_norm = fill(D, 0.1f, 1.0f);
        L.k_norm = fill(D, 0.1f, 1.0f);
        L.gate_proj = fill(I * H, 0.25f);
        L.up_proj = fill(I * H, 0.25f);
        L.down_proj = fill(H * I, 0.2f);
        w.layers.push_back(std::move(L));
    }
    return w;
}

Qwen3VLConfig random_vl_config(const Qwen3Weights& w) {
    Qwen3VLConfig c;
    c.text = w.config;
    c.image_token_id = 30;
    c.video_token_id = 31;
    c.vision_start_token_id = 32;
    c.vision_end_token_id = 33;
    c.vision.spatial_merge_size = 2;
    c.vision.out_hidden_size = w.config.hidden_size;
    return c;
}

ImageFeatures random_image(GridThw g, int hidden, int levels, std::uint32_t seed) {
    std::mt19937 rng(seed);
    std::normal_distribution<float> nd(0.0f, 1.0f);
    ImageFeatures im;
    im.grid = g;
    const std::size_t n = static_cast<std::size_t>(image_token_count(g, 2)) * static_cast<std::size_t>(hidden);
    im.embeds.resize(n);
    for (auto& x : im.embeds) x = nd(rng);
    im.deepstack.assign(static_cast<std::size_t>(levels), std::vector<float>(n));
    for (auto& d : im.deepstack)
        for (auto& x : d) x = 0.5f * nd(rng);
    return im;
}

double max_abs(const std::vector<float>& a, const std::vector<float>& b) {
    EXPECT_EQ(a.size(), b.size());
    double m = 0;
    for (std::size_t i = 0; i < a.size() && i < b.size(); ++i) m = std::max(m, std::abs(double(a[i]) - double(b[i])));
    return m;
}

}  // namespace

// ---------------------------------------------------------------- config.json

TEST(Qwen3VlConfig, ParsesTransformers5AndFourStyleConfigs) {
    const Qwen3VLConfig c = parse_qwen3vl_config(good_config().dump(), "cfg.json");
    EXPECT_EQ(c.architecture, "Qwen3VLForConditionalGeneration");
    EXPECT_EQ(c.text.hidden_size, 64);
    EXPECT_EQ(c.text.num_key_value_heads, 2);
    EXPECT_EQ(c.text.head_dim, 16);
    EXPECT_EQ(c.text.vocab_size, 300);
    EXPECT_EQ(c.text.rope_theta, 5000000.0);
    EXPECT_EQ(c.text.mrope_section, (std::vector<int>{4, 2, 2}));
    EXPECT_FALSE(c.text.tie_word_embeddings);
    EXPECT_EQ(c.image_token_id, 290);
    EXPECT_EQ(c.video_token_id, 291);
    EXPECT_EQ(c.vision_start_token_id, 292);
    EXPECT_EQ(c.vision_end_token_id, 293);
    EXPECT_EQ(c.vision.depth, 3);
    EXPECT_EQ(c.vision.spatial_merge_size, 2);
    EXPECT_EQ(c.vision.deepstack_visual_indexes, (std::vector<int>{0, 1}));

    // transformers 4.57: rope_theta at text_config level, MRoPE keys in rope_scaling.
    json v4 = good_config();
    v4["text_config"].erase("rope_parameters");
    v4["text_config"]["rope_theta"] = 123.0;
    v4["text_config"]["rope_scaling"] = json::parse(R"({"rope_type": "default", "mrope_section": [2, 3, 3], "mrope_interleaved": true})");
    const Qwen3VLConfig c4 = parse_qwen3vl_config(v4.dump(), "cfg.json");
    EXPECT_EQ(c4.text.rope_theta, 123.0);
    EXPECT_EQ(c4.text.mrope_section, (std::vector<int>{2, 3, 3}));

    // Absent: Qwen3VLTextConfig's defaults (rope_theta 5e6, head_dim 128, mrope [24, 20, 20]).
    json bare = good_config();
    bare["text_config"].erase("rope_parameters");
    bare["text_config"].erase("head_dim");
    const Qwen3VLConfig cb = parse_qwen3vl_config(bare.dump(), "cfg.json");
    EXPECT_EQ(cb.text.head_dim, 128);
    EXPECT_EQ(cb.text.rope_theta, 5000000.0);
    EXPECT_EQ(cb.text.mrope_section, (std::vector<int>{24, 20, 20}));

    // tie_word_embeddings from either level.
    json tied = good_config();
    tied["tie_word_embeddings"] = true;
    tied["text_config"].erase("tie_word_embeddings");
    EXPECT_TRUE(parse_qwen3vl_config(tied.dump(), "cfg.json").text.tie_word_embeddings);
    tied.erase("tie_word_embeddings");
    tied["text_config"]["tie_word_embeddings"] = true;
    EXPECT_TRUE(parse_qwen3vl_config(tied.dump(), "cfg.json").text.tie_word_embeddings);
}

TEST(Qwen3VlConfig, BadConfigsNameTheField) {
    const auto expect = [](json j, const std::string& needle) {
        const std::string msg = parse_error(j);
        EXPECT_NE(msg.find(needle), std::string::npos) << "want '" << needle << "' in '" << msg << "'";
        EXPECT_NE(msg.find("cfg.json"), std::string::npos) << msg;
    };
    json j = good_config();
    j["model_type"] = "qwen3_vl_moe";
    expect(j, "model_type");
    j = good_config();
    j["text_config"]["model_type"] = "qwen3";
    expect(j, "text_config: model_type");
    j = good_config();
    j["text_config"]["rope_parameters"]["mrope_interleaved"] = false;
    expect(j, "mrope_interleaved");
    j = good_config();
    j["text_config"]["rope_parameters"]["mrope_section"] = {4, 2, 3};
    expect(j, "mrope_section");
    j = good_config();
    j["text_config"]["rope_parameters"]["mrope_section"] = {6, 2};
    expect(j, "mrope_section");
    j = good_config();
    j["text_config"]["rope_parameters"]["mrope_section"] = {4, -2, 6};
    expect(j, "mrope_section");
    j = good_config();
    j["text_config"]["rope_parameters"]["rope_type"] = "yarn";
    expect(j, "rope_type");
    j = good_config();
    j["text_config"]["rope_scaling"] = json::parse(R"({"rope_type": "default", "mrope_section": [2, 3, 3]})");
    expect(j, "differ");  // rope_scaling and rope_parameters disagree
    j = good_config();
    j["text_config"].erase("hidden_size");
    expect(j, "text_config: missing 'hidden_size'");
    j = good_config();
    j["text_config"]["num_key_value_heads"] = 3;
    expect(j, "num_key_value_heads");
    j = good_config();
    j["image_token_id"] = 300;
    expect(j, "image_token_id");
    j = good_config();
    j.erase("vision_start_token_id");  // the default 151652 is outside this vocab of 300
    expect(j, "'vision_start_token_id' is absent");
    j = good_config();
    j["vision_end_token_id"] = 292;
    expect(j, "token ids must differ");
    j = good_config();
    j["tie_word_embeddings"] = true;
    expect(j, "tie_word_embeddings");
    j = good_config();
    j.erase("text_config");
    expect(j, "text_config");
    j = good_config();
    j.erase("vision_config");
    expect(j, "vision_config");
    j = good_config();
    j["vision_config"]["out_hidden_size"] = 32;
    expect(j, "out_hidden_size");
    j = good_config();
    j["vision_config"]["hidden_act"] = "relu";
    expect(j, "hidden_act");
    EXPECT_NE(parse_error(json::array()), "");
}

// ------------------------------------------------------- placeholders and positions

TEST(Qwen3VlPositions, ExpandsBareAndWrappedPlaceholders) {
    const std::vector<GridThw> grids{{1, 4, 6}, {1, 2, 2}};  // 6 and 1 image tokens
    const std::vector<int> bare{5, 90, 7, 90};
    EXPECT_EQ(expand_image_placeholders(bare, grids, kTok),
              (std::vector<int>{5, 92, 90, 90, 90, 90, 90, 90, 93, 7, 92, 90, 93}));
    const std::vector<int> wrapped{5, 92, 90, 93, 7, 90};
    EXPECT_EQ(expand_image_placeholders(wrapped, grids, kTok),
              (std::vector<int>{5, 92, 90, 90, 90, 90, 90, 90, 93, 7, 92, 90, 93}));
    EXPECT_THROW(expand_image_placeholders(std::vector<int>{90, 90}, grids, kTok), ModelError);  // expanded already
    EXPECT_THROW(expand_image_placeholders(std::vector<int>{90}, grids, kTok), ModelError);      // fewer than grids
    EXPECT_THROW(expand_image_placeholders(std::vector<int>{90, 1, 90, 2, 90}, grids, kTok), ModelError);
    EXPECT_THROW(expand_image_placeholders(std::vector<int>{92, 90, 1, 90}, grids, kTok), ModelError);  // half wrapped
    EXPECT_THROW(expand_image_placeholders(std::vector<int>{91, 90, 90}, grids, kTok), ModelError);     // video
    EXPECT_THROW(image_token_count({1, 3, 4}, 2), ModelError);
    EXPECT_THROW(image_token_count({0, 2, 2}, 2), ModelError);
    EXPECT_EQ(image_token_count({2, 4, 6}, 2), 12);
}

TEST(Qwen3VlPositions, HandWorkedPrompt) {
    // text 5, then image (1, 4, 6) -> merged grid 1 x 2 x 3 starting at position 2, then text.
    const std::vector<GridThw> grids{{1, 4, 6}, {1, 2, 2}};
    const std::vector<int> ids = expand_image_placeholders(std::vector<int>{5, 90, 7, 90, 8}, grids, kTok);
    ASSERT_EQ(ids.size(), 14u);
    const MropePositions m = mrope_positions(ids, grids, kTok);
    // rows: 5 vs [6 image] ve 7 vs [1 image] ve 8
    const std::vector<int> t{0, 1, 2, 2, 2, 2, 2, 2, 5, 6, 7, 8, 9, 10};
    const std::vector<int> h{0, 1, 2, 2, 2, 3, 3, 3, 5, 6, 7, 8, 9, 10};
    const std::vector<int> w{0, 1, 2, 3, 4, 2, 3, 4, 5, 6, 7, 8, 9, 10};
    EXPECT_EQ(m.pos[0], t);
    EXPECT_EQ(m.pos[1], h);
    EXPECT_EQ(m.pos[2], w);
    EXPECT_EQ(m.rope_delta, 11 - 14);
    EXPECT_EQ(m.image_rows, (std::vector<int>{2, 3, 4, 5, 6, 7, 11}));
    EXPECT_EQ(m.image_first, (std::vector<int>{2, 11}));

    // Two frames: t runs 0..1; the next text follows max(t, h', w') = 3 of the first image.
    const std::vector<GridThw> video_like{{2, 2, 6}};
    const std::vector<int> ids2 = expand_image_placeholders(std::vector<int>{90, 4}, video_like, kTok);
    const MropePositions m2 = mrope_positions(ids2, video_like, kTok);
    EXPECT_EQ(m2.pos[0], (std::vector<int>{0, 1, 1, 1, 2, 2, 2, 4, 5}));
    EXPECT_EQ(m2.pos[1], (std::vector<int>{0, 1, 1, 1, 1, 1, 1, 4, 5}));
    EXPECT_EQ(m2.pos[2], (std::vector<int>{0, 1, 2, 3, 1, 2, 3, 4, 5}));
    EXPECT_EQ(m2.rope_delta, 6 - 9);

    // Text only: positions are the slots, delta 0.
    const MropePositions m3 = mrope_positions(std::vector<int>{1, 2, 3}, {}, kTok);
    EXPECT_EQ(m3.pos[0], (std::vector<int>{0, 1, 2}));
    EXPECT_EQ(m3.pos[2], (std::vector<int>{0, 1, 2}));
    EXPECT_EQ(m3.rope_delta, 0);
}

TEST(Qwen3VlPositions, CountMismatchesAreErrors) {
    const std::vector<GridThw> one{{1, 4, 4}};  // 4 tokens
    EXPECT_NO_THROW(mrope_positions(std::vector<int>{92, 90, 90, 90, 90, 93}, one, kTok));
    EXPECT_THROW(mrope_positions(std::vector<int>{92, 90, 90, 90, 93}, one, kTok), ModelError);           // 3 of 4
    EXPECT_THROW(mrope_positions(std::vector<int>{92, 90, 90, 90, 90, 90, 93}, one, kTok), ModelError);   // 5 of 4
    EXPECT_THROW(mrope_positions(std::vector<int>{92, 90, 90, 90, 90, 93, 92, 90, 90, 90, 90, 93}, one, kTok),
                 ModelError);  // more images than grids
    EXPECT_THROW(mrope_positions(std::vector<int>{1, 2}, one, kTok), ModelError);                         // fewer
    EXPECT_THROW(mrope_positions(std::vector<int>{1, 90, 90, 90, 90, 93}, one, kTok), ModelError);        // no start
    EXPECT_THROW(mrope_positions(std::vector<int>{92, 90, 90, 90, 90}, one, kTok), ModelError);           // no end
    EXPECT_THROW(mrope_positions(std::vector<int>{92, 91, 93}, {}, kTok), ModelError);                    // video
    EXPECT_THROW(mrope_positions(std::vector<int>{}, {}, kTok), ModelError);
    try {
        mrope_positions(std::vector<int>{92, 90, 90, 90, 93}, one, kTok);
    } catch (const ModelError& e) {
        EXPECT_NE(std::string(e.what()).find("needs 4 image tokens"), std::string::npos) << e.what();
    }
}

// ------------------------------------------------------------------ MRoPE kernel

TEST(Qwen3VlMrope, InterleavedAxesAgainstFloat64Rotation) {
    const int D = 16, NH = 3;
    const std::array<int, 3> section{4, 2, 2};
    // Frequency i of head_dim 16 follows t, h, w, t, h, w, t, t (h below 6, w below 6).
    const int axis[8] = {0, 1, 2, 0, 1, 2, 0, 0};
    for (int i = 0; i < 8; ++i) EXPECT_EQ(cpu::mrope_axis(i, section), axis[i]) << i;
    const std::vector<float> inv = cpu::rope_inv_freq(D, 5000000.0);
    std::mt19937 rng(3);
    std::uniform_real_distribution<float> ud(-1, 1);
    std::vector<float> x(NH * D);
    for (auto& v : x) v = ud(rng);
    const std::array<int, 3> pos{7, 40, 1234};
    std::vector<float> y = x;
    cpu::mrope(y.data(), NH, D, pos, inv, section);
    for (int h = 0; h < NH; ++h)
        for (int i = 0; i < 8; ++i) {
            const double a = double(pos[static_cast<std::size_t>(axis[i])]) * double(inv[static_cast<std::size_t>(i)]);
            const double x1 = x[h * D + i], x2 = x[h * D + i + 8];
            EXPECT_NEAR(y[h * D + i], x1 * std::cos(a) - x2 * std::sin(a), 2e-4);
            EXPECT_NEAR(y[h * D + i + 8], x2 * std::cos(a) + x1 * std::sin(a), 2e-4);
        }
    // Equal positions: exactly Qwen3's RoPE.
    for (const int p : {0, 5, 999}) {
        std::vector<float> a = x, b = x;
        cpu::mrope(a.data(), NH, D, {p, p, p}, inv, section);
        cpu::rope(b.data(), NH, D, p, inv);
        EXPECT_EQ(a, b) << p;
    }
}

// --------------------------------------------------- forward rows, closed forms

TEST(Qwen3VlForward, TextOnlyMropeIsBitIdenticalToQwen3) {
    const Qwen3Cpu plain(random_weights({}));
    const Qwen3Cpu mrope(random_weights({2, 1, 1}));
    const std::vector<int> prompt{3, 17, 5, 39, 0, 22, 8};
    KVCache a = plain.new_cache(), b = mrope.new_cache();
    EXPECT_EQ(plain.prefill(a, prompt, true), mrope.prefill(b, prompt, true));
    KVCache* pa = &a;
    KVCache* pb = &b;
    const int tok = 11;
    EXPECT_EQ(plain.decode(std::span<KVCache* const>(&pa, 1), std::span<const int>(&tok, 1)),
              mrope.decode(std::span<KVCache* const>(&pb, 1), std::span<const int>(&tok, 1)));
    EXPECT_THROW({ const Qwen3Cpu bad(random_weights({2, 1, 2})); }, ModelError);  // sums to 5, not head_dim / 2
}

TEST(Qwen3VlForward, EmbedRowsZeroDeepstackAndShiftedPositions) {
    const Qwen3Cpu m(random_weights({2, 1, 1}));
    const int H = m.config().hidden_size;
    const std::vector<int> prompt{3, 17, 5, 39, 0, 22};
    KVCache ref_cache = m.new_cache();
    const std::vector<float> ref = m.prefill(ref_cache, prompt, true);
    std::vector<int> out(prompt.size());
    for (std::size_t i = 0; i < out.size(); ++i) out[i] = static_cast<int>(i);
    const Qwen3Weights w = random_weights({2, 1, 1});  // the same weights: the embedding rows
    const auto rows_for = [&](KVCache& c, int shift, bool embed) {
        std::vector<ForwardRow> rows;
        for (std::size_t i = 0; i < prompt.size(); ++i) {
            const int p = static_cast<int>(i) + shift;
            rows.push_back({&c, static_cast<int>(i), {p, p, p}, prompt[i],
                            embed ? w.embed.data() + static_cast<std::size_t>(prompt[i]) * H : nullptr});
        }
        return rows;
    };
    {  // the token's own embedding as the row input, and a DeepStack of zeros: the same bits
        KVCache c = m.new_cache();
        const std::vector<float> zeros(2 * 3 * static_cast<std::size_t>(H), 0.0f);
        const DeepstackInput ds{{1, 2, 4}, 2, zeros.data()};
        EXPECT_EQ(m.forward(rows_for(c, 0, true), out, &ds), ref);
    }
    {  // every rope position shifted by 1000: attention sees only differences
        KVCache c = m.new_cache();
        EXPECT_LT(max_abs(m.forward(rows_for(c, 1000, false), out), ref), 2e-4);
    }
    {  // a DeepStack on row 2 after layer 0 leaves rows 0 and 1 alone and changes row 2
        KVCache c = m.new_cache();
        std::vector<float> add(static_cast<std::size_t>(H), 0.5f);
        const DeepstackInput ds{{2}, 1, add.data()};
        const std::vector<float> got = m.forward(rows_for(c, 0, false), out, &ds);
        const std::size_t V = static_cast<std::size_t>(m.config().vocab_size);
        EXPECT_TRUE(std::equal(got.begin(), got.begin() + static_cast<std::ptrdiff_t>(2 * V), ref.begin()));
        EXPECT_GT(max_abs(std::vector<float>(got.begin() + 2 * V, got.begin() + 3 * V),
                          std::vector<float>(ref.begin() + 2 * V, ref.begin() + 3 * V)),
                  1e-3);
    }
    {  // bad rows
        KVCache c = m.new_cache();
        auto rows = rows_for(c, 0, false);
        rows[3].slot = 4;
        EXPECT_THROW(m.forward(rows, out), ModelError);
        rows = rows_for(c, 0, false);
        rows[0].token = 40;
        EXPECT_THROW(m.forward(rows, out), ModelError);
        rows = rows_for(c, 0, false);
        const std::vector<int> bad_out{6};
        EXPECT_THROW(m.forward(rows, bad_out), ModelError);
        std::vector<float> add(3 * static_cast<std::size_t>(H));
        const DeepstackInput too_deep{{0}, 3, add.data()};
        EXPECT_THROW(m.forward(rows, out, &too_deep), ModelError);
        const DeepstackInput bad_row{{6}, 1, add.data()};
        EXPECT_THROW(m.forward(rows, out, &bad_row), ModelError);
        EXPECT_EQ(c.length(), 0);
    }
}

TEST(Qwen3VlForward, DecodeAfterImagePrefillMatchesOnePrefill) {
    const Qwen3Weights w = random_weights({2, 1, 1});
    const Qwen3VLCpu vl(random_vl_config(w), w);
    const int H = w.config.hidden_size, V = w.config.vocab_size;
    std::vector<ImageFeatures> images{random_image({1, 4, 6}, H, 2, 1), random_image({1, 2, 4}, H, 2, 2)};
    std::vector<GridThw> grids{images[0].grid, images[1].grid};
    const std::vector<int> ids = vl.expand_prompt(std::vector<int>{4, 30, 9, 12, 30, 7}, grids);
    const std::vector<int> tail{21, 2, 30};  // an image token after the prompt is text
    // The prompt, then the tail as a second text chunk.
    VlSequence one = vl.new_sequence();
    const std::vector<float> head = vl.prefill(one, ids, images, true);
    const int delta = one.rope_delta;
    EXPECT_EQ(delta, mrope_positions(ids, grids, vl.vision_tokens()).rope_delta);
    EXPECT_LT(delta, 0);
    const std::vector<float> tail_one = vl.prefill(one, tail, {}, true);
    EXPECT_EQ(one.rope_delta, delta);
    // Token by token through decode.
    VlSequence two = vl.new_sequence();
    EXPECT_LT(max_abs(vl.prefill(two, ids, images, true), head), 1e-6);
    for (std::size_t i = 0; i < tail.size(); ++i) {
        VlSequence* p = &two;
        const std::vector<float> lg = vl.decode(std::span<VlSequence* const>(&p, 1), std::span<const int>(&tail[i], 1));
        EXPECT_LT(max_abs(lg, std::vector<float>(tail_one.begin() + static_cast<std::ptrdiff_t>(i * V),
                                                  tail_one.begin() + static_cast<std::ptrdiff_t>((i + 1) * V))),
                  1e-5)
            << i;
    }
    // The deepstack matters: without it the image rows' logits move.
    std::vector<ImageFeatures> flat = images;
    for (auto& im : flat) im.deepstack.clear();
    VlSequence three = vl.new_sequence();
    EXPECT_GT(max_abs(vl.prefill(three, ids, flat, true), head), 1e-3);
    // Errors leave the sequence as it was.
    VlSequence four = vl.new_sequence();
    std::vector<ImageFeatures> short_embeds = images;
    short_embeds[1].embeds.pop_back();
    EXPECT_THROW(vl.prefill(four, ids, short_embeds), ModelError);
    std::vector<ImageFeatures> mixed = images;
    mixed[1].deepstack.pop_back();
    EXPECT_THROW(vl.prefill(four, ids, mixed), ModelError);
    EXPECT_THROW(vl.prefill(four, ids, std::span<const ImageFeatures>(images).first(1)), ModelError);
    EXPECT_EQ(four.cache.length(), 0);
    EXPECT_EQ(four.rope_delta, 0);
}

TEST(Qwen3VlForward, GenerateRunsOnTheCausalLm) {
    const Qwen3Weights w = random_weights({2, 1, 1});
    const Qwen3VLCpu vl(random_vl_config(w), w);
    const int H = w.config.hidden_size;
    std::vector<ImageFeatures> images{random_image({1, 4, 4}, H, 2, 7)};
    const std::vector<int> ids = vl.expand_prompt(std::vector<int>{4, 30, 9}, std::vector<GridThw>{images[0].grid});
    // Reference: prefill then greedy decode by hand.
    VlSequence s = vl.new_sequence();
    std::vector<float> lg = vl.prefill(s, ids, images);
    std::vector<int> want;
    for (int step = 0; step < 6; ++step) {
        const int t = static_cast<int>(std::max_element(lg.begin(), lg.end()) - lg.begin());
        want.push_back(t);
        VlSequence* p = &s;
        lg = vl.decode(std::span<VlSequence* const>(&p, 1), std::span<const int>(&t, 1));
    }
    Qwen3VLCpuLm lm(vl);
    lm.queue_images(images);
    GenerateOptions g;
    g.max_new = 6;
    g.sampling.greedy = true;
    const auto gens = generate(lm, nullptr, ids, 2, g);  // two samples: the fork keeps the delta
    EXPECT_EQ(gens[0].ids, want);
    EXPECT_EQ(gens[1].ids, want);
    EXPECT_EQ(lm.queued_images(), 0u);
    // No queued image for a prompt with one: an error, not a silent text prompt.
    EXPECT_THROW(generate(lm, nullptr, ids, 1, g), ModelError);
}

// ---------------------------------------------------------- transformers golden

namespace {

using cadmate::vl_test::fixture_dir;
using cadmate::vl_test::floats2d;
using cadmate::vl_test::golden_images;

}  // namespace

#define REQUIRE_VL_FIXTURE()                                                                                  \
    if (!std::filesystem::exists(fixture_dir() + "/golden.json"))                                             \
    GTEST_SKIP() << fixture_dir() << " absent: run scripts/make_qwen3vl_fixture.py on a machine with torch + " \
                                     "transformers"

TEST(Qwen3VlGolden, ConfigAndPositions) {
    REQUIRE_VL_FIXTURE();
    const Qwen3VLConfig c = load_qwen3vl_config(fixture_dir() + "/config.json");
    EXPECT_EQ(c.text.mrope_section, (std::vector<int>{4, 2, 2}));
    EXPECT_EQ(c.text.rope_theta, 5000000.0);
    EXPECT_EQ(c.image_token_id, 290);
    const json g = json::parse(read_text_file(fixture_dir() + "/golden.json"));
    const VisionTokenIds tok{c.image_token_id, c.video_token_id, c.vision_start_token_id, c.vision_end_token_id,
                             c.vision.spatial_merge_size};
    ASSERT_EQ(g["cases"].size(), 3u);
    for (const auto& cs : g["cases"]) {
        const auto ids = cs["input_ids"].get<std::vector<int>>();
        std::vector<GridThw> grids;
        for (const int i : cs["images"].get<std::vector<int>>()) {
            const auto thw = g["images"][static_cast<std::size_t>(i)]["grid_thw"].get<std::vector<int>>();
            grids.push_back({thw[0], thw[1], thw[2]});
        }
        const MropePositions m = mrope_positions(ids, grids, tok);
        const auto want = cs["position_ids"].get<std::vector<std::vector<int>>>();
        ASSERT_EQ(want.size(), 3u);
        for (int a = 0; a < 3; ++a) EXPECT_EQ(m.pos[static_cast<std::size_t>(a)], want[static_cast<std::size_t>(a)]) << a;
        EXPECT_EQ(m.rope_delta, cs["rope_delta"].get<int>());
        // The prompt builder gives the same ids from one placeholder per image.
        std::vector<int> placeholders;
        for (std::size_t i = 0; i < ids.size(); ++i)
            if (ids[i] != tok.image || (i > 0 && ids[i - 1] != tok.image)) placeholders.push_back(ids[i]);
        EXPECT_EQ(expand_image_placeholders(placeholders, grids, tok), ids);
    }
}

TEST(Qwen3VlGolden, LogitsAndGreedyWithGoldenVisionOutputs) {
    REQUIRE_VL_FIXTURE();
    const Qwen3VLCpu vl(fixture_dir());
    const int V = vl.config().text.vocab_size;
    const json g = json::parse(read_text_file(fixture_dir() + "/golden.json"));
    const std::vector<ImageFeatures> all = golden_images(g);
    double worst = 0;
    for (std::size_t ci = 0; ci < g["cases"].size(); ++ci) {
        const auto& cs = g["cases"][ci];
        const auto ids = cs["input_ids"].get<std::vector<int>>();
        std::vector<ImageFeatures> images;
        for (const int i : cs["images"].get<std::vector<int>>()) images.push_back(all.at(static_cast<std::size_t>(i)));
        const auto want = cs["logits"].get<std::vector<std::vector<double>>>();
        ASSERT_EQ(want.size(), ids.size());
        VlSequence s = vl.new_sequence();
        const std::vector<float> got = vl.prefill(s, ids, images, true);
        EXPECT_EQ(s.rope_delta, cs["rope_delta"].get<int>());
        for (std::size_t t = 0; t < ids.size(); ++t) {
            ASSERT_EQ(want[t].size(), static_cast<std::size_t>(V));
            double m = 0;
            for (int v = 0; v < V; ++v)
                m = std::max(m, std::abs(double(got[t * V + static_cast<std::size_t>(v)]) - want[t][static_cast<std::size_t>(v)]));
            EXPECT_LT(m, 1e-4) << "case " << ci << " position " << t;
            worst = std::max(worst, m);
        }
        Qwen3VLCpuLm lm(vl);
        lm.queue_images(images);
        GenerateOptions opt;
        opt.max_new = static_cast<int>(cs["greedy"].size());
        opt.sampling.greedy = true;
        EXPECT_EQ(generate(lm, nullptr, ids, 1, opt)[0].ids, cs["greedy"].get<std::vector<int>>()) << "case " << ci;
    }
    std::printf("[ Qwen3-VL golden ] max |logit - transformers| = %.3g\n", worst);
}

TEST(Qwen3VlGolden, EndToEndFromPixelValues) {
    REQUIRE_VL_FIXTURE();
    // The vision encoder on the golden pixel_values (each case's images in one batched pass),
    // then the text side: transformers' logits again, to 1e-4.
    const Qwen3VLCpu vl(fixture_dir());
    const Qwen3VLVisionCpu enc(load_vision_weights(Checkpoint(fixture_dir(), vl.config().text), vl.config().vision));
    const int V = vl.config().text.vocab_size;
    const json g = json::parse(read_text_file(fixture_dir() + "/golden.json"));
    double worst = 0;
    int checked = 0;
    for (std::size_t ci = 0; ci < g["cases"].size(); ++ci) {
        const auto& cs = g["cases"][ci];
        const auto used = cs["images"].get<std::vector<int>>();
        if (used.empty()) continue;
        std::vector<float> pixels;
        std::vector<GridThw> grids;
        for (const int i : used) {
            const auto& im = g["images"][static_cast<std::size_t>(i)];
            const std::vector<float> pv = floats2d(im["pixel_values"]);
            pixels.insert(pixels.end(), pv.begin(), pv.end());
            const auto thw = im["grid_thw"].get<std::vector<int>>();
            grids.push_back({thw[0], thw[1], thw[2]});
        }
        const std::vector<ImageFeatures> images =
            split_vision_output(enc.forward(pixels, grids), grids, vl.config().vision.spatial_merge_size);
        const auto ids = cs["input_ids"].get<std::vector<int>>();
        const auto want = cs["logits"].get<std::vector<std::vector<double>>>();
        VlSequence s = vl.new_sequence();
        const std::vector<float> got = vl.prefill(s, ids, images, true);
        for (std::size_t t = 0; t < ids.size(); ++t) {
            double m = 0;
            for (int v = 0; v < V; ++v)
                m = std::max(m, std::abs(double(got[t * V + static_cast<std::size_t>(v)]) - want[t][static_cast<std::size_t>(v)]));
            EXPECT_LT(m, 1e-4) << "case " << ci << " position " << t;
            worst = std::max(worst, m);
        }
        ++checked;
    }
    EXPECT_EQ(checked, 2);
    std::printf("[ Qwen3-VL golden ] end to end from pixel_values: max |logit - transformers| = %.3g\n", worst);
}

// ------------------------------------- images appended to a live sequence (multi-turn)

TEST(Qwen3VlGolden, SplitPrefillTakesTheSecondImageInTheSecondCall) {
    REQUIRE_VL_FIXTURE();
    // Golden case 0 (two images) fed as two calls split between the images, the second
    // image queued only before the second call: every position's logits are still
    // transformers' (so are the positions get_rope_index gives the whole prompt).
    const Qwen3VLCpu vl(fixture_dir());
    const int V = vl.config().text.vocab_size;
    const json g = json::parse(read_text_file(fixture_dir() + "/golden.json"));
    const std::vector<ImageFeatures> all = golden_images(g);
    const auto& cs = g["cases"][0];
    const auto ids = cs["input_ids"].get<std::vector<int>>();
    const auto used = cs["images"].get<std::vector<int>>();
    ASSERT_EQ(used.size(), 2u);
    const auto want = cs["logits"].get<std::vector<std::vector<double>>>();
    const std::size_t first_end = static_cast<std::size_t>(std::find(ids.begin(), ids.end(), 293) - ids.begin());
    const std::size_t split = first_end + 2;  // after the first image's vision_end and one text token
    ASSERT_LT(split, ids.size());
    ASSERT_NE(ids[split - 1], 292);
    ASSERT_NE(std::find(ids.begin() + static_cast<std::ptrdiff_t>(split), ids.end(), 292), ids.end());

    Qwen3VLCpuLm lm(vl);
    const int s = lm.new_sequence();
    const auto steps = [&](std::size_t b, std::size_t e) {
        std::vector<LmStep> st;
        for (std::size_t i = b; i < e; ++i) st.push_back({s, ids[i]});
        return st;
    };
    const auto rows = [](std::size_t n) {
        std::vector<int> r(n);
        for (std::size_t i = 0; i < n; ++i) r[i] = static_cast<int>(i);
        return r;
    };
    lm.queue_images(s, std::vector<ImageFeatures>{all.at(static_cast<std::size_t>(used[0]))});
    std::vector<float> got = lm.forward(steps(0, split), rows(split));
    EXPECT_EQ(lm.queued_images(s), 0u);
    // The second part names an image nobody queued yet: an error that feeds nothing.
    EXPECT_THROW(lm.forward(steps(split, ids.size()), rows(ids.size() - split)), ModelError);
    EXPECT_EQ(lm.length(s), static_cast<int>(split));
    lm.queue_images(s, std::vector<ImageFeatures>{all.at(static_cast<std::size_t>(used[1]))});
    const std::vector<float> second = lm.forward(steps(split, ids.size()), rows(ids.size() - split));
    got.insert(got.end(), second.begin(), second.end());
    EXPECT_EQ(lm.queued_images(s), 0u);
    EXPECT_EQ(lm.rope_delta(s), cs["rope_delta"].get<int>());
    double worst = 0;
    for (std::size_t t = 0; t < ids.size(); ++t) {
        double m = 0;
        for (int v = 0; v < V; ++v)
            m = std::max(m, std::abs(double(got[t * V + static_cast<std::size_t>(v)]) - want[t][static_cast<std::size_t>(v)]));
        EXPECT_LT(m, 1e-4) << "position " << t;
        worst = std::max(worst, m);
    }
    std::printf("[ Qwen3-VL golden ] split prefill: max |logit - transformers| = %.3g\n", worst);
}

TEST(Qwen3VlGolden, PrefillDecodeAppendWithImageMatchesOnePrefill) {
    REQUIRE_VL_FIXTURE();
    // A conversation: prompt with image A, two decoded tokens, then (a later turn) text with
    // image B appended to the live sequence, fed to it and to a fork made while B was
    // queued. One prefill of the whole conversation (positions by mrope_positions over all
    // of it, which the golden test ties to get_rope_index) is the reference for every row.
    const Qwen3VLCpu vl(fixture_dir());
    const int V = vl.config().text.vocab_size;
    const json g = json::parse(read_text_file(fixture_dir() + "/golden.json"));
    const std::vector<ImageFeatures> all = golden_images(g);
    const ImageFeatures& a = all.at(0);
    const ImageFeatures& b = all.at(1);  // grid (1, 4, 6): h != w, so a wrong axis shows
    const std::vector<int> prompt = vl.expand_prompt(std::vector<int>{5, 17, 290, 42, 7}, std::vector<GridThw>{a.grid});
    const std::vector<int> decoded{11, 12};
    const std::vector<int> turn = vl.expand_prompt(std::vector<int>{8, 292, 290, 293, 9, 250, 3}, std::vector<GridThw>{b.grid});
    std::vector<int> whole = prompt;
    whole.insert(whole.end(), decoded.begin(), decoded.end());
    whole.insert(whole.end(), turn.begin(), turn.end());
    VlSequence ref = vl.new_sequence();
    const std::vector<float> want = vl.prefill(ref, whole, std::vector<ImageFeatures>{a, b}, true);
    const VisionTokenIds tok = vl.vision_tokens();
    EXPECT_EQ(ref.rope_delta, mrope_positions(whole, std::vector<GridThw>{a.grid, b.grid}, tok).rope_delta);

    Qwen3VLCpuLm lm(vl);
    const int s = lm.new_sequence();
    lm.queue_images(s, std::vector<ImageFeatures>{a});
    std::vector<LmStep> steps;
    std::vector<int> rows;
    for (const int id : prompt) {
        rows.push_back(static_cast<int>(steps.size()));
        steps.push_back({s, id});
    }
    std::vector<float> got = lm.forward(steps, rows);
    for (const int id : decoded) {
        const LmStep st{s, id};
        const std::vector<float> lg = lm.forward(std::span<const LmStep>(&st, 1), std::vector<int>{0});
        got.insert(got.end(), lg.begin(), lg.end());
    }
    const auto feats = std::make_shared<const ImageFeatures>(b);
    lm.queue_images(s, std::vector<std::shared_ptr<const ImageFeatures>>{feats});
    const int f = lm.fork(s);
    EXPECT_EQ(lm.rope_delta(f), lm.rope_delta(s));
    EXPECT_EQ(lm.queued_images(f), 1u);
    EXPECT_EQ(feats.use_count(), 3);  // ours, s's, f's: shared, not copied
    steps.clear();
    rows.clear();
    for (const int seq : {s, f})
        for (const int id : turn) {
            rows.push_back(static_cast<int>(steps.size()));
            steps.push_back({seq, id});
        }
    const std::vector<float> both = lm.forward(steps, rows);
    EXPECT_EQ(lm.queued_images(s), 0u);
    EXPECT_EQ(lm.queued_images(f), 0u);
    EXPECT_EQ(feats.use_count(), 1);  // each consumed its own reference once
    EXPECT_EQ(lm.rope_delta(s), ref.rope_delta);
    EXPECT_EQ(lm.rope_delta(f), ref.rope_delta);
    const std::size_t T = turn.size(), head = prompt.size() + decoded.size();
    ASSERT_EQ(both.size(), 2 * T * V);
    for (int copy = 0; copy < 2; ++copy) {
        std::vector<float> seq = got;
        seq.insert(seq.end(), both.begin() + static_cast<std::ptrdiff_t>(copy * T * V),
                   both.begin() + static_cast<std::ptrdiff_t>((copy + 1) * T * V));
        ASSERT_EQ(seq.size(), want.size());
        for (std::size_t t = 0; t < whole.size(); ++t) {
            double m = 0;
            for (int v = 0; v < V; ++v) {
                const std::size_t k = t * V + static_cast<std::size_t>(v);
                m = std::max(m, std::abs(double(seq[k]) - double(want[k])));
            }
            EXPECT_LT(m, 1e-5) << (copy ? "fork" : "sequence") << " row " << t << (t >= head ? " (appended turn)" : "");
        }
    }
    // A generated image token (one decode step, no run around it) is text, not an image.
    const LmStep stray{s, tok.image};
    VlSequence* r = &ref;
    const std::vector<float> stray_want = vl.decode(std::span<VlSequence* const>(&r, 1), std::span<const int>(&tok.image, 1));
    EXPECT_LT(max_abs(lm.forward(std::span<const LmStep>(&stray, 1), std::vector<int>{0}), stray_want), 1e-5);
    // A run whose length is not the queued image's: refused, the image stays queued.
    lm.queue_images(f, std::vector<ImageFeatures>{a});
    const std::vector<int> wrong = vl.expand_prompt(std::vector<int>{290}, std::vector<GridThw>{b.grid});
    std::vector<LmStep> bad;
    for (const int id : wrong) bad.push_back({f, id});
    const int len = lm.length(f);
    EXPECT_THROW(lm.forward(bad, std::vector<int>{0}), ModelError);
    EXPECT_EQ(lm.length(f), len);
    EXPECT_EQ(lm.queued_images(f), 1u);
    lm.release(f);
    lm.release(s);
}
