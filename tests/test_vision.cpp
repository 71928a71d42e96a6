// The Qwen3-VL vision path (issue 11): configs, smart_resize, the bicubic resize, patch
// order, position interpolation, 2-D rotary and the encoder. Closed forms and brute force
// where they exist; transformers' own numbers from tests/fixtures/qwen3vl-tiny
// (scripts/make_qwen3vl_fixture.py: golden.json, the PNGs, the checkpoint) for the rest.
// The fixture's PNGs are also committed as raw RGB (image*.rgb) so the model tests need no
// PNG decoder; with rendering built, VisionFixture.RgbFilesAreThePngs checks the two agree.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <random>

#include "model/checkpoint/checkpoint.hpp"
#include "model/checkpoint/read_text.hpp"
#include "model/common/model_error.hpp"
#include "model/qwen3/kernels.hpp"
#include "model/vision/image_preprocess.hpp"
#include "model/vision/vision_encoder_cpu.hpp"
#include "model/vision/vision_kernels.hpp"
#include "model/vision/vision_positions.hpp"
#include "gpu_test_util.hpp"
#include "model_test_util.hpp"
#include "vl_test_util.hpp"

#ifdef CADMATE_HAVE_RENDER
#include "render/png_io.hpp"
#endif

using namespace cadmate::model;
using cadmate::model_test::source_path;
using cadmate::test::max_abs_diff;
namespace vl_test = cadmate::vl_test;

namespace {

const std::string kFixture = "tests/fixtures/qwen3vl-tiny";

// Expects `f` to throw a ModelError whose message holds every fragment.
template <class F>
void expect_model_error(F&& f, std::initializer_list<std::string> fragments) {
    try {
        f();
        ADD_FAILURE() << "no error";
    } catch (const ModelError& e) {
        const std::string msg = e.what();
        for (const auto& s : fragments) EXPECT_NE(msg.find(s), std::string::npos) << "want '" << s << "' in: " << msg;
    }
}

nlohmann::json vision_json() {
    return nlohmann::json::parse(R"({"depth": 3, "hidden_size": 32, "intermediate_size": 64, "num_heads": 2,
        "in_channels": 3, "patch_size": 16, "temporal_patch_size": 2, "spatial_merge_size": 2, "out_hidden_size": 64,
        "num_position_embeddings": 16, "deepstack_visual_indexes": [0, 1], "hidden_act": "gelu_pytorch_tanh"})");
}

std::vector<std::uint8_t> read_bytes(const std::string& path) {
    std::ifstream f(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

struct Fixture {
    std::string dir;
    nlohmann::json golden;
    Qwen3VLVisionConfig vision;
    ImageProcessorConfig proc;
};

// Null (and the test skips) until scripts/make_qwen3vl_fixture.py has written the fixture.
const Fixture* fixture() {
    static const std::unique_ptr<const Fixture> f = []() -> std::unique_ptr<const Fixture> {
        const std::string dir = source_path(kFixture);
        if (!std::filesystem::exists(dir + "/golden.json")) return nullptr;
        auto x = std::make_unique<Fixture>();
        x->dir = dir;
        x->golden = nlohmann::json::parse(read_text_file(dir + "/golden.json"));
        const auto cfg = nlohmann::json::parse(read_text_file(dir + "/config.json"));
        x->vision = parse_vision_config(cfg.at("vision_config"), dir + "/config.json");
        x->proc = load_image_processor_config(dir + "/preprocessor_config.json");
        return x;
    }();
    return f.get();
}

#define REQUIRE_FIXTURE()                                                                                   \
    const Fixture* fx = fixture();                                                                          \
    if (!fx) GTEST_SKIP() << kFixture << " absent: run scripts/make_qwen3vl_fixture.py (torch + transformers)"

const Qwen3VLVisionCpu& fixture_encoder() {
    static const Qwen3VLVisionCpu enc(load_vision_weights(Checkpoint(fixture()->dir, Qwen3Config{}), fixture()->vision));
    return enc;
}

struct Rgb {
    int width = 0, height = 0;
    std::vector<std::uint8_t> px;
    RgbImageView view() const { return {width, height, px}; }
};

// image*.rgb beside image*.png (width x height RGB8, rows top first).
Rgb fixture_rgb(const std::string& png_name, int width, int height) {
    Rgb r{width, height, read_bytes(fixture()->dir + "/" + png_name.substr(0, png_name.size() - 4) + ".rgb")};
    EXPECT_EQ(r.px.size(), static_cast<std::size_t>(width) * height * 3) << png_name;
    return r;
}

// The script's SIZES (height, width) per image index.
constexpr int kSizes[3][2] = {{64, 64}, {64, 96}, {50, 70}};

}  // namespace

// ---------------------------------------------------------------- configs

TEST(VisionConfig, ParsesFieldsAndRefusesWhatItCannotRun) {
    const auto c = parse_vision_config(vision_json(), "cfg.json");
    EXPECT_EQ(c.depth, 3);
    EXPECT_EQ(c.head_dim(), 16);
    EXPECT_EQ(c.grid_per_side(), 4);
    EXPECT_EQ(c.patch_dim(), 3 * 2 * 16 * 16);
    EXPECT_EQ(c.deepstack_visual_indexes, (std::vector<int>{0, 1}));
    EXPECT_DOUBLE_EQ(c.rope_theta, 10000.0);
    // Absent fields: transformers' Qwen3VLVisionConfig defaults.
    const auto d = parse_vision_config(nlohmann::json::object(), "cfg.json");
    EXPECT_EQ(d.depth, 27);
    EXPECT_EQ(d.hidden_size, 1152);
    EXPECT_EQ(d.num_position_embeddings, 2304);
    EXPECT_EQ(d.deepstack_visual_indexes, (std::vector<int>{8, 16, 24}));

    auto with = [](const char* key, nlohmann::json v) {
        auto j = vision_json();
        j[key] = std::move(v);
        return j;
    };
    expect_model_error([&] { parse_vision_config(with("hidden_act", "quick_gelu"), "cfg.json"); },
                       {"cfg.json", "hidden_act", "quick_gelu"});
    expect_model_error([&] { parse_vision_config(with("num_position_embeddings", 15), "cfg.json"); },
                       {"cfg.json", "num_position_embeddings", "square"});
    expect_model_error([&] { parse_vision_config(with("num_heads", 3), "cfg.json"); }, {"num_heads"});
    expect_model_error([&] { parse_vision_config(with("num_heads", 16), "cfg.json"); }, {"multiple of 4"});
    expect_model_error([&] { parse_vision_config(with("deepstack_visual_indexes", {0, 3}), "cfg.json"); },
                       {"deepstack_visual_indexes", "3"});
    expect_model_error([&] { parse_vision_config(with("deepstack_visual_indexes", {1, 1}), "cfg.json"); },
                       {"twice"});
    expect_model_error([&] { parse_vision_config(with("depth", 0), "cfg.json"); }, {"depth"});
    expect_model_error([&] { parse_vision_config(with("patch_size", "16"), "cfg.json"); }, {"patch_size"});
    expect_model_error(
        [&] { parse_vision_config(with("rope_parameters", {{"rope_type", "yarn"}}), "cfg.json"); }, {"yarn"});
    expect_model_error([&] { parse_vision_config(nlohmann::json::array(), "cfg.json"); }, {"cfg.json", "object"});
}

TEST(VisionConfig, ImageProcessorConfig) {
    const auto c = parse_image_processor_config(
        R"({"patch_size": 16, "merge_size": 2, "temporal_patch_size": 2, "image_mean": [0.5, 0.5, 0.5],
            "image_std": [0.5, 0.25, 0.5], "size": {"shortest_edge": 1024, "longest_edge": 16384}, "resample": 3})",
        "pp.json");
    EXPECT_EQ(c.factor(), 32);
    EXPECT_EQ(c.min_pixels, 1024);
    EXPECT_EQ(c.max_pixels, 16384);
    EXPECT_DOUBLE_EQ(c.image_std[1], 0.25);
    // min_pixels / max_pixels win over size (transformers' backward-compatible override).
    const auto o = parse_image_processor_config(
        R"({"size": {"shortest_edge": 1024, "longest_edge": 16384}, "min_pixels": 4096, "max_pixels": 8192})", "pp.json");
    EXPECT_EQ(o.min_pixels, 4096);
    EXPECT_EQ(o.max_pixels, 8192);
    const auto d = parse_image_processor_config("{}", "pp.json");  // Qwen2VLImageProcessor defaults
    EXPECT_EQ(d.patch_size, 14);
    EXPECT_EQ(d.min_pixels, 56 * 56);
    EXPECT_EQ(d.max_pixels, 28 * 28 * 1280);
    expect_model_error([] { parse_image_processor_config(R"({"resample": 2})", "pp.json"); }, {"pp.json", "resample"});
    expect_model_error([] { parse_image_processor_config(R"({"image_std": [0.5, 0, 0.5]})", "pp.json"); },
                       {"image_std"});
    expect_model_error([] { parse_image_processor_config(R"({"image_mean": [0.5, 0.5]})", "pp.json"); },
                       {"image_mean"});
    expect_model_error([] { parse_image_processor_config(R"({"min_pixels": 9000, "max_pixels": 8192})", "pp.json"); },
                       {"min pixels"});
    expect_model_error([] { parse_image_processor_config("[1]", "pp.json"); }, {"pp.json"});
}

// ---------------------------------------------------------------- smart_resize

TEST(VisionSmartResize, HandWorkedRules) {
    using A = std::array<int, 2>;
    EXPECT_EQ(smart_resize(64, 96, 32, 1024, 16384), (A{64, 96}));  // already on the grid, inside the range
    // Python's round is half-to-even: 80/32 = 2.5 -> 2, 112/32 = 3.5 -> 4.
    EXPECT_EQ(smart_resize(80, 112, 32, 1024, 1 << 20), (A{64, 128}));
    // 100x100 rounds to 96x96 = 9216 < 65536: beta = sqrt(65536/10000) = 2.56, ceil(256/32)*32 = 256.
    EXPECT_EQ(smart_resize(100, 100, 32, 65536, 1 << 24), (A{256, 256}));
    // 1000x500 rounds to 992x512 > 100000: beta = sqrt(500000/100000) = 2.236..,
    // floor(447.2/32)*32 = 416, floor(223.6/32)*32 = 192.
    EXPECT_EQ(smart_resize(1000, 500, 32, 1024, 100000), (A{416, 192}));
    // A side that floors to 0 is kept at one factor.
    EXPECT_EQ(smart_resize(40, 4000, 32, 32, 40000), (A{32, 1984}));
    expect_model_error([] { smart_resize(10, 2001, 32, 1024, 1 << 24); }, {"aspect ratio"});
    expect_model_error([] { smart_resize(0, 64, 32, 1024, 16384); }, {"positive"});
}

TEST(VisionSmartResize, MatchesTransformersOnEveryGoldenCase) {
    REQUIRE_FIXTURE();
    const auto& cases = fx->golden.at("smart_resize");
    ASSERT_FALSE(cases.empty());
    for (const auto& c : cases) {
        const int h = c["h"], w = c["w"];
        const long long lo = c["min_pixels"], hi = c["max_pixels"];
        if (c.contains("error")) {
            EXPECT_THROW(smart_resize(h, w, 32, lo, hi), ModelError) << h << "x" << w;
        } else {
            EXPECT_EQ(smart_resize(h, w, 32, lo, hi), (c["out"].get<std::array<int, 2>>())) << h << "x" << w;
        }
    }
}

// ---------------------------------------------------------------- bicubic resize

namespace {

// The same antialiased Keys filter in double, horizontal pass then vertical, clamped to
// [0, 255] between them as an 8-bit intermediate must be, but with no fixed point and no
// rounding: the library arithmetic may differ from it only by rounding.
std::vector<double> resize_reference(const std::vector<std::uint8_t>& src, int w, int h, int ow, int oh) {
    auto cubic = [](double x) {
        x = std::abs(x);
        if (x < 1) return (1.5 * x - 2.5) * x * x + 1;
        if (x < 2) return ((-0.5 * x + 2.5) * x - 4) * x + 2;
        return 0.0;
    };
    auto axis = [&](int in, int out) {
        std::vector<std::vector<double>> wts(static_cast<std::size_t>(out), std::vector<double>(in, 0.0));
        const double scale = double(in) / out, fs = std::max(1.0, scale);
        for (int o = 0; o < out; ++o) {
            const double center = (o + 0.5) * scale;
            double total = 0;
            for (int i = 0; i < in; ++i) total += wts[o][i] = cubic((i + 0.5 - center) / fs);
            for (int i = 0; i < in; ++i) wts[o][i] /= total;
        }
        return wts;
    };
    std::vector<double> cur(src.begin(), src.end());
    if (ow != w) {
        const auto wx = axis(w, ow);
        std::vector<double> next(static_cast<std::size_t>(ow) * h * 3);
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < ow; ++x)
                for (int c = 0; c < 3; ++c) {
                    double s = 0;
                    for (int sx = 0; sx < w; ++sx) s += wx[x][sx] * cur[(std::size_t(y) * w + sx) * 3 + c];
                    next[(std::size_t(y) * ow + x) * 3 + c] = std::clamp(s, 0.0, 255.0);
                }
        cur.swap(next);
    }
    if (oh != h) {
        const auto wy = axis(h, oh);
        std::vector<double> next(static_cast<std::size_t>(ow) * oh * 3);
        for (int y = 0; y < oh; ++y)
            for (int x = 0; x < ow * 3; ++x) {
                double s = 0;
                for (int sy = 0; sy < h; ++sy) s += wy[y][sy] * cur[std::size_t(sy) * ow * 3 + x];
                next[std::size_t(y) * ow * 3 + x] = std::clamp(s, 0.0, 255.0);
            }
        cur.swap(next);
    }
    return cur;
}

}  // namespace

TEST(VisionResize, IdentityConstantsAndTheDoubleFilter) {
    std::mt19937 rng(3);
    std::vector<std::uint8_t> img(static_cast<std::size_t>(23) * 17 * 3);
    for (auto& v : img) v = static_cast<std::uint8_t>(rng() % 256);
    for (auto flavor : {BicubicFlavor::Torchvision, BicubicFlavor::Pillow}) {
        EXPECT_EQ(resize_bicubic_rgb8(img, 23, 17, 23, 17, flavor), img);  // unchanged size: the same bytes
        const std::vector<std::uint8_t> flat(static_cast<std::size_t>(23) * 17 * 3, 137);
        for (auto v : resize_bicubic_rgb8(flat, 23, 17, 40, 9, flavor)) ASSERT_EQ(v, 137);
        // Up in one axis, down in the other, and both ways round.
        for (auto [ow, oh] : {std::pair{40, 9}, std::pair{11, 31}, std::pair{23, 32}, std::pair{64, 17}}) {
            const auto got = resize_bicubic_rgb8(img, 23, 17, ow, oh, flavor);
            const auto ref = resize_reference(img, 23, 17, ow, oh);
            ASSERT_EQ(got.size(), ref.size());
            double worst = 0;
            for (std::size_t i = 0; i < got.size(); ++i) worst = std::max(worst, std::abs(got[i] - ref[i]));
            // Half a level of rounding after the first pass, carried by the second pass's
            // weights (absolute sum under 1.2), plus half a level after the second.
            EXPECT_LT(worst, 1.15) << ow << "x" << oh;
        }
    }
    expect_model_error([&] { resize_bicubic_rgb8(img, 23, 16, 8, 8); }, {"bytes"});
}

// ---------------------------------------------------------------- preprocessing

// With rescale and normalise off the patch values are the bytes themselves, so HF's
// reshape/permute can be followed index by index: a generic 9-d transpose, the way numpy
// does it, of the planar (frame, channel, y, x) stack.
TEST(VisionPreprocess, PatchOrderIsTransformersReshapeAndPermute) {
    ImageProcessorConfig cfg;
    cfg.patch_size = 2;
    cfg.merge_size = 2;
    cfg.temporal_patch_size = 2;
    cfg.do_resize = cfg.do_rescale = cfg.do_normalize = false;
    const int W = 8, H = 12, ps = 2, m = 2, tps = 2, C = 3;
    std::vector<std::uint8_t> img(static_cast<std::size_t>(W) * H * 3);
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x)
            for (int c = 0; c < 3; ++c) img[(std::size_t(y) * W + x) * 3 + c] = static_cast<std::uint8_t>((y * W + x) + 96 * c);
    const PixelValues pv = preprocess_image({W, H, img}, cfg);
    const int gh = H / ps, gw = W / ps;
    ASSERT_EQ(pv.grids.size(), 1u);
    EXPECT_EQ(pv.grids[0].t, 1);
    EXPECT_EQ(pv.grids[0].h, gh);
    EXPECT_EQ(pv.grids[0].w, gw);
    ASSERT_EQ(pv.row_len, C * tps * ps * ps);
    ASSERT_EQ(pv.data.size(), std::size_t(gh * gw) * pv.row_len);
    // Source tensor (t=1, tps, C, gh/m, m, ps, gw/m, m, ps) over frames that repeat the image.
    const std::array<int, 9> shape{1, tps, C, gh / m, m, ps, gw / m, m, ps};
    auto source = [&](const std::array<int, 9>& i) {
        const int y = (i[3] * m + i[4]) * ps + i[5], x = (i[6] * m + i[7]) * ps + i[8];
        return static_cast<float>(img[(std::size_t(y) * W + x) * 3 + i[2]]);
    };
    const std::array<int, 9> perm{0, 3, 6, 4, 7, 2, 1, 5, 8};
    std::array<int, 9> idx{};  // index over the permuted dims, row-major
    for (std::size_t flat = 0; flat < pv.data.size(); ++flat) {
        std::array<int, 9> src{};
        for (int d = 0; d < 9; ++d) src[perm[d]] = idx[d];
        ASSERT_EQ(pv.data[flat], source(src)) << "flat " << flat;
        for (int d = 8; d >= 0; --d) {
            if (++idx[d] < shape[perm[d]]) break;
            idx[d] = 0;
        }
    }
    expect_model_error([&] { preprocess_image({W, H - 1, img}, cfg); }, {"bytes"});
    expect_model_error([&] { preprocess_image({W, H - 2, std::span(img).first(W * (H - 2) * 3)}, cfg); },
                       {"multiple of 4"});
}

TEST(VisionPreprocess, NormalisationMatchesBothLibrariesFormulas) {
    ImageProcessorConfig cfg;  // CLIP mean/std, 1/255
    for (int x : {0, 1, 77, 128, 255})
        for (int c = 0; c < 3; ++c) {
            const double want = (x / 255.0 - cfg.image_mean[c]) / cfg.image_std[c];
            EXPECT_NEAR(normalize_pixel(static_cast<std::uint8_t>(x), c, cfg), want, 1e-6);
            EXPECT_NEAR(normalize_pixel(static_cast<std::uint8_t>(x), c, cfg, BicubicFlavor::Pillow), want, 1e-6);
        }
}

TEST(VisionPreprocess, PixelValuesMatchTransformers) {
    REQUIRE_FIXTURE();
    const auto& images = fx->golden.at("images");
    ASSERT_EQ(images.size(), 3u);
    for (int i = 0; i < 3; ++i) {
        const auto& im = images[i];
        const Rgb rgb = fixture_rgb(im["file"], kSizes[i][1], kSizes[i][0]);
        const PixelValues pv = preprocess_image(rgb.view(), fx->proc);
        const GridThw g = vl_test::grid_of(im);
        ASSERT_EQ(pv.grids.size(), 1u);
        EXPECT_EQ(pv.grids[0].t, g.t);
        EXPECT_EQ(pv.grids[0].h, g.h);
        EXPECT_EQ(pv.grids[0].w, g.w);
        const double diff = max_abs_diff(pv.data, vl_test::floats2d(im["pixel_values"]));
        // Images 0 and 1 are not resized; image 2 (50x70 -> 64x64) goes through the
        // reproduced torchvision fixed-point bicubic, bytes identical to torch's.
        EXPECT_LT(diff, 1e-5) << im["file"];
        if (i == 2) {
            // Pillow's 22-bit weights round some pixels differently: one 8-bit level at most
            // (2/255 after normalising with std 0.5).
            const PixelValues pil = preprocess_image(rgb.view(), fx->proc, BicubicFlavor::Pillow);
            const double d = max_abs_diff(pil.data, vl_test::floats2d(im["pixel_values"]));
            EXPECT_LT(d, 2.0 / 255 + 1e-5);
            EXPECT_GT(d, 1e-3);  // measured: the flavours do differ on this image
            std::printf("image2: torchvision flavour max |diff| %.3g, Pillow flavour %.3g\n", diff, d);
        }
    }
}

// ---------------------------------------------------------------- positions

TEST(VisionPositions, MergeBlockOrderByIndexBookkeeping) {
    const GridThw g{2, 4, 6};
    const auto coords = vision_patch_coords(g, 2);
    ASSERT_EQ(coords.size(), 48u);
    for (int n = 0; n < 48; ++n) {
        const int k = n % 24, block = k / 4, in = k % 4;  // 4 patches per 2x2 block, 3 blocks per block row
        EXPECT_EQ(coords[n][0], (block / 3) * 2 + in / 2) << n;
        EXPECT_EQ(coords[n][1], (block % 3) * 2 + in % 2) << n;
    }
}

TEST(VisionPositions, LinspaceAndInterpolation) {
    const auto l = linspace_f32(0.0f, 3.0f, 6);
    const float step = 3.0f / 5.0f;
    EXPECT_EQ(l, (std::vector<float>{0.0f, step, 2 * step, 3.0f - 2 * step, 3.0f - step, 3.0f}));
    EXPECT_EQ(linspace_f32(0.0f, 3.0f, 4), (std::vector<float>{0, 1, 2, 3}));
    // On the table's own 4x4 grid each token reads exactly its row of the table.
    const auto native = vision_pos_taps({1, 4, 4}, 4, 2);
    const auto coords = vision_patch_coords({1, 4, 4}, 2);
    for (std::size_t n = 0; n < native.size(); ++n) {
        EXPECT_EQ(native[n].row[0], coords[n][0] * 4 + coords[n][1]);
        EXPECT_EQ(native[n].weight[0], 1.0f);
        for (int k = 1; k < 4; ++k) EXPECT_EQ(native[n].weight[k], 0.0f);
    }
    // A table linear in (row, col) interpolates to the sampled coordinates themselves.
    const GridThw g{1, 6, 10};
    const int side = 5;
    const auto taps = vision_pos_taps(g, side, 2);
    const auto gc = vision_patch_coords(g, 2);
    for (std::size_t n = 0; n < taps.size(); ++n) {
        double r = 0, c = 0, wsum = 0;
        for (int k = 0; k < 4; ++k) {
            r += taps[n].weight[k] * (taps[n].row[k] / side);
            c += taps[n].weight[k] * (taps[n].row[k] % side);
            wsum += taps[n].weight[k];
        }
        EXPECT_NEAR(wsum, 1.0, 1e-6);
        EXPECT_NEAR(r, gc[n][0] * (side - 1.0) / (g.h - 1), 1e-5);
        EXPECT_NEAR(c, gc[n][1] * (side - 1.0) / (g.w - 1), 1e-5);
    }
}

TEST(VisionPositions, RotaryByHand) {
    const int D = 8;  // quarters of 2: inv_freq = 1 / 10000^(2i/4) = {1, 0.01}
    const auto inv = cpu::rope_inv_freq(D / 2, 10000.0);
    ASSERT_EQ(inv.size(), 2u);
    EXPECT_FLOAT_EQ(inv[1], 0.01f);
    const std::vector<float> x{1, 2, 3, 4, 5, 6, 7, 8};
    auto y = x;
    vision_rope(y.data(), D, 0, 0, inv);
    EXPECT_EQ(y, x);  // position (0, 0): identity
    y = x;
    const int r = 3, c = 7;
    vision_rope(y.data(), D, r, c, inv);
    const double ang[4] = {r * 1.0, r * 0.01, c * 1.0, c * 0.01};  // element i and i + 4 share angle i
    for (int i = 0; i < 4; ++i) {
        EXPECT_NEAR(y[i], x[i] * std::cos(ang[i]) - x[i + 4] * std::sin(ang[i]), 1e-5) << i;
        EXPECT_NEAR(y[i + 4], x[i + 4] * std::cos(ang[i]) + x[i] * std::sin(ang[i]), 1e-5) << i;
    }
}

// ---------------------------------------------------------------- kernels

TEST(VisionKernels, LayerNormGeluAndSegmentAttention) {
    const std::vector<float> x{1, 2, 3, 4}, w{1, 2, 1, 1}, b{0, 0, 1, 0};
    std::vector<float> y(4);
    cpu::layer_norm(x.data(), y.data(), 1, 4, w.data(), b.data(), 0.0);
    const double s = std::sqrt(1.25);  // biased variance of 1..4
    EXPECT_NEAR(y[0], -1.5 / s, 1e-6);
    EXPECT_NEAR(y[1], -1.0 / s, 1e-6);
    EXPECT_NEAR(y[2], 0.5 / s + 1, 1e-6);
    EXPECT_NEAR(y[3], 1.5 / s, 1e-6);
    std::vector<float> g{1.0f, -0.5f};
    cpu::gelu_erf(g.data(), 2);
    EXPECT_NEAR(g[0], 0.5 * (1 + std::erf(1 / std::sqrt(2.0))), 1e-6);
    EXPECT_NEAR(g[1], -0.25 * (1 + std::erf(-0.5 / std::sqrt(2.0))), 1e-6);
    std::vector<float> t{1.0f, -0.5f};
    cpu::gelu_tanh(t.data(), 2);
    auto tanh_gelu = [](double v) { return 0.5 * v * (1 + std::tanh(std::sqrt(2 / M_PI) * (v + 0.044715 * v * v * v))); };
    EXPECT_NEAR(t[0], tanh_gelu(1.0), 1e-6);
    EXPECT_NEAR(t[1], tanh_gelu(-0.5), 1e-6);

    // Attention against a float64 brute force; 70 rows makes a segment span two query blocks.
    const int heads = 2, d = 4, hid = heads * d;
    const std::vector<cpu::Segment> segs{{0, 70}, {70, 1}, {71, 5}};
    const int rows = 76;
    std::mt19937 rng(5);
    std::normal_distribution<float> nd;
    std::vector<float> qkv(static_cast<std::size_t>(rows) * 3 * hid), out(static_cast<std::size_t>(rows) * hid);
    for (auto& v : qkv) v = nd(rng);
    cpu::segment_attention(qkv.data(), out.data(), heads, d, segs, 0.5f);
    for (const auto& sg : segs)
        for (int i = sg.start; i < sg.start + sg.length; ++i)
            for (int h = 0; h < heads; ++h) {
                std::vector<double> p;
                double mx = -1e300, sum = 0;
                for (int j = sg.start; j < sg.start + sg.length; ++j) {
                    double dot = 0;
                    for (int e = 0; e < d; ++e) dot += double(qkv[i * 3 * hid + h * d + e]) * qkv[j * 3 * hid + hid + h * d + e];
                    p.push_back(dot * 0.5);
                    mx = std::max(mx, p.back());
                }
                for (auto& v : p) sum += v = std::exp(v - mx);
                for (int e = 0; e < d; ++e) {
                    double o = 0;
                    for (int j = 0; j < sg.length; ++j) o += p[j] / sum * qkv[(sg.start + j) * 3 * hid + 2 * hid + h * d + e];
                    EXPECT_NEAR(out[i * hid + h * d + e], o, 1e-5) << i << " " << h;
                }
            }
    // A segment of one row attends only to itself: its output is its own value.
    for (int e = 0; e < hid; ++e) EXPECT_FLOAT_EQ(out[70 * hid + e], qkv[70 * 3 * hid + 2 * hid + e]);
}

// ---------------------------------------------------------------- encoder vs transformers

TEST(VisionEncoder, EmbedsAndDeepstackMatchTransformers) {
    REQUIRE_FIXTURE();
    const auto& enc = fixture_encoder();
    for (const auto& im : fx->golden.at("images")) {
        const GridThw g = vl_test::grid_of(im);
        const std::vector<float> pv = vl_test::floats2d(im["pixel_values"]);
        const VisionOutput out = enc.forward(pv, std::span(&g, 1));
        const auto [de, dd] = vl_test::expect_golden_features(out, im, g);
        std::printf("%s: embeds max |diff| %.3g, deepstack %.3g\n", im["file"].get<std::string>().c_str(), de, dd);
    }
}

// From the raw pixels through our own preprocessing to HF's embeddings: the whole path.
TEST(VisionEncoder, FromPixelsToEmbeds) {
    REQUIRE_FIXTURE();
    const auto& images = fx->golden.at("images");
    for (int i = 0; i < 3; ++i) {
        const Rgb rgb = fixture_rgb(images[i]["file"], kSizes[i][1], kSizes[i][0]);
        const PixelValues pv = preprocess_image(rgb.view(), fx->proc);
        const VisionOutput out = fixture_encoder().forward(pv.data, pv.grids);
        EXPECT_LT(max_abs_diff(out.embeds, vl_test::floats2d(images[i]["embeds"])), 1e-4) << i;
    }
}

TEST(VisionEncoder, SeveralImagesInOneCallEqualOneAtATime) {
    REQUIRE_FIXTURE();
    const auto& enc = fixture_encoder();
    std::vector<Rgb> rgbs;
    std::vector<RgbImageView> views;
    for (int i = 0; i < 3; ++i) rgbs.push_back(fixture_rgb(fx->golden["images"][i]["file"], kSizes[i][1], kSizes[i][0]));
    for (const auto& r : rgbs) views.push_back(r.view());
    const PixelValues all = preprocess_images(views, fx->proc);
    ASSERT_EQ(all.grids.size(), 3u);
    const VisionOutput joint = enc.forward(all.data, all.grids);
    ASSERT_EQ(joint.tokens_per_image.size(), 3u);
    std::size_t off = 0;
    for (int i = 0; i < 3; ++i) {
        const PixelValues one = preprocess_image(views[i], fx->proc);
        const VisionOutput o = enc.forward(one.data, one.grids);
        ASSERT_EQ(joint.tokens_per_image[i], o.tokens());
        const std::size_t n = o.embeds.size();
        const std::vector<float> part(joint.embeds.begin() + off, joint.embeds.begin() + off + n);
        EXPECT_LT(max_abs_diff(part, o.embeds), 1e-6) << i;
        for (std::size_t k = 0; k < o.deepstack.size(); ++k) {
            const std::vector<float> dk(joint.deepstack[k].begin() + off, joint.deepstack[k].begin() + off + n);
            EXPECT_LT(max_abs_diff(dk, o.deepstack[k]), 1e-6) << i << " deepstack " << k;
        }
        off += n;
    }
    EXPECT_EQ(off, joint.embeds.size());
}

TEST(VisionEncoder, BadRequestsAreErrors) {
    REQUIRE_FIXTURE();
    const auto& enc = fixture_encoder();
    const std::vector<float> pv(static_cast<std::size_t>(16) * 1536, 0.0f);
    const GridThw ok{1, 4, 4}, odd{1, 4, 3}, zero{0, 4, 4};
    expect_model_error([&] { enc.forward(std::span(pv).first(1536 * 15), std::span(&ok, 1)); }, {"pixel_values"});
    expect_model_error([&] { enc.forward(pv, std::span(&odd, 1)); }, {"grid_thw", "spatial_merge_size"});
    expect_model_error([&] { enc.forward(pv, std::span(&zero, 1)); }, {"grid_thw"});
    expect_model_error([&] { enc.forward(pv, {}); }, {"no images"});
}

// ---------------------------------------------------------------- weights

TEST(VisionWeights, ShapesAreCheckedAgainstTheConfig) {
    REQUIRE_FIXTURE();
    const Checkpoint ckpt(fx->dir, Qwen3Config{});
    EXPECT_EQ(vision_prefix(ckpt), "model.visual.");
    auto cfg = fx->vision;
    cfg.intermediate_size = 48;
    expect_model_error([&] { load_vision_weights(ckpt, cfg); },
                       {"model.visual.blocks.0.mlp.linear_fc1.weight", "[64, 32]", "[48, 32]"});
    cfg = fx->vision;
    cfg.out_hidden_size = 32;
    expect_model_error([&] { load_vision_weights(ckpt, cfg); }, {"model.visual.merger.linear_fc2.weight"});
    cfg = fx->vision;
    cfg.depth = 4;
    expect_model_error([&] { load_vision_weights(ckpt, cfg); }, {"model.visual.blocks.3.norm1.weight"});
    cfg = fx->vision;
    cfg.depth = 2;
    expect_model_error([&] { load_vision_weights(ckpt, cfg); }, {"blocks.2", "depth"});
    cfg = fx->vision;
    cfg.deepstack_visual_indexes = {0};
    expect_model_error([&] { load_vision_weights(ckpt, cfg); }, {"deepstack_merger_list.1", "deepstack_visual_indexes"});
    // Hand-built weights are checked too before a forward can read past them.
    auto w = load_vision_weights(ckpt, fx->vision);
    w.blocks[1].qkv_b.pop_back();
    expect_model_error([&] { Qwen3VLVisionCpu bad(std::move(w)); }, {"blocks.1.attn.qkv.bias"});
}

// The older `visual.` prefix: the fixture's tensors renamed into a new safetensors file.
TEST(VisionWeights, AcceptsTheOlderVisualPrefix) {
    REQUIRE_FIXTURE();
    const Checkpoint src(fx->dir, Qwen3Config{});
    nlohmann::json header = nlohmann::json::object();
    std::string data;
    for (const auto& name : src.names()) {
        if (name.rfind("model.visual.", 0) != 0) continue;
        const TensorView& t = src.tensor(name);
        ASSERT_EQ(t.dtype, DType::F32);
        header[name.substr(6)] = {{"dtype", "F32"}, {"shape", t.shape}, {"data_offsets", {data.size(), data.size() + t.data.size()}}};
        data += std::string(t.data);
    }
    const auto dir = cadmate::model_test::temp_dir("vision_prefix");
    cadmate::model_test::write_file(dir / "model.safetensors", cadmate::model_test::safetensors_bytes(header.dump(), data));
    const Checkpoint old(dir.string(), Qwen3Config{});
    EXPECT_EQ(vision_prefix(old), "visual.");
    const auto a = load_vision_weights(old, fx->vision), b = load_vision_weights(src, fx->vision);
    EXPECT_EQ(a.patch_w, b.patch_w);
    EXPECT_EQ(a.deepstack[1].fc2_w, b.deepstack[1].fc2_w);
    std::filesystem::remove_all(dir);
    // No vision tensors at all.
    const auto empty = cadmate::model_test::temp_dir("vision_none");
    cadmate::model_test::write_file(empty / "model.safetensors", cadmate::model_test::safetensors_bytes("{}", ""));
    expect_model_error([&] { vision_prefix(Checkpoint(empty.string(), Qwen3Config{})); },
                       {"no vision encoder"});
    std::filesystem::remove_all(empty);
}

// ---------------------------------------------------------------- the committed raw RGB

TEST(VisionFixture, RgbFilesAreThePngs) {
    REQUIRE_FIXTURE();
#ifdef CADMATE_HAVE_RENDER
    for (int i = 0; i < 3; ++i) {
        const std::string name = "image" + std::to_string(i);
        const cadmate::Image png = cadmate::read_png(fx->dir + "/" + name + ".png");
        ASSERT_EQ(png.width, kSizes[i][1]);
        ASSERT_EQ(png.height, kSizes[i][0]);
        const auto rgb = read_bytes(fx->dir + "/" + name + ".rgb");
        EXPECT_TRUE(rgb == png.rgb) << name << ".rgb differs from " << name << ".png";
    }
#else
    GTEST_SKIP() << "rendering (libpng) not built: the .rgb files are checked against the PNGs when CADMATE_RENDER is on";
#endif
}
