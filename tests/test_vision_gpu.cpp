// The CUDA Qwen3-VL vision encoder against its CPU twins (issue 11): each kernel on random
// inputs against model/vision/vision_kernels.hpp, vision_positions.hpp or the CPU encoder's
// own arithmetic written out (LayerNorm, bias + GELU, bias + residual, patch bias +
// interpolated positions, bias + 2-D rotary, segment attention for every head_dim shape of
// the kernel, frames of different sizes); the whole encoder in fp32 against transformers'
// golden outputs (tests/fixtures/qwen3vl-tiny, 1e-4) and the CPU encoder (also on larger and
// two-frame grids); bf16 near fp32; bad inputs are errors. Skipped with a message without a GPU.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <vector>

#include "gpu_test_util.hpp"
#include "model/checkpoint/checkpoint.hpp"
#include "model/checkpoint/read_text.hpp"
#include "model/common/model_error.hpp"
#include "model/qwen3/kernels.hpp"
#include "model/vision/vision_config.hpp"
#include "model/vision/vision_encoder_cpu.hpp"
#include "model/vision/vision_kernels.hpp"
#include "model/vision/vision_positions.hpp"
#include "model/vision/vision_weights.hpp"
#include "model_test_util.hpp"
#include "vl_test_util.hpp"

#if CADMATE_HAVE_CUDA
#include <cuda_runtime.h>

#include "kernels/common/device_buffer.hpp"
#include "kernels/model/lm_kernels.hpp"
#include "kernels/vision/vision_gpu.hpp"
#include "kernels/vision/vision_kernels.hpp"
#endif

using namespace cadmate;
using model::GridThw;

#if CADMATE_HAVE_CUDA
using gpu::DeviceBuffer;
using gpu::LmType;
using test::bf16_round;
using test::max_abs_diff;
using test::randn;
using test::upload_typed;

namespace {

double max_abs(const std::vector<float>& a) {
    double m = 0;
    for (float x : a) m = std::max(m, double(std::abs(x)));
    return m;
}

// n values of type t on the device, widened to fp32.
std::vector<float> download_typed(const DeviceBuffer& b, std::size_t n, LmType t) {
    std::vector<float> v(n);
    if (t == LmType::f32) {
        b.download(v.data(), n * 4);
        return v;
    }
    std::vector<std::uint16_t> raw(n);
    b.download(raw.data(), n * 2);
    for (std::size_t i = 0; i < n; ++i) {
        const std::uint32_t u = std::uint32_t(raw[i]) << 16;
        std::memcpy(&v[i], &u, 4);
    }
    return v;
}

// |got - want| <= rel |want| + abs at every element; reports the first failure.
void expect_close(const std::vector<float>& got, const std::vector<float>& want, double rel, double abs,
                  const std::string& what) {
    ASSERT_EQ(got.size(), want.size()) << what;
    for (std::size_t i = 0; i < got.size(); ++i)
        ASSERT_NEAR(got[i], want[i], rel * std::abs(want[i]) + abs) << what << " at " << i;
}

const char* type_name(LmType t) { return t == LmType::f32 ? "fp32" : "bf16"; }

template <class F>
void expect_model_error(F&& f, std::initializer_list<std::string> fragments) {
    try {
        f();
        ADD_FAILURE() << "no error";
    } catch (const model::ModelError& e) {
        const std::string msg = e.what();
        for (const auto& s : fragments) EXPECT_NE(msg.find(s), std::string::npos) << "want '" << s << "' in: " << msg;
    }
}

// The committed transformers fixture (scripts/make_qwen3vl_fixture.py).
struct Fixture {
    std::string dir;
    nlohmann::json golden;
    model::Qwen3VLVisionConfig vision;
    model::Qwen3VLVisionWeights weights;
};

const Fixture& fixture() {
    static const Fixture f = [] {
        Fixture x;
        x.dir = model_test::source_path("tests/fixtures/qwen3vl-tiny");
        x.golden = nlohmann::json::parse(model::read_text_file(x.dir + "/golden.json"));
        const auto cfg = nlohmann::json::parse(model::read_text_file(x.dir + "/config.json"));
        x.vision = model::parse_vision_config(cfg.at("vision_config"), x.dir + "/config.json");
        x.weights = model::load_vision_weights(model::Checkpoint(x.dir, model::Qwen3Config{}), x.vision);
        return x;
    }();
    return f;
}

std::vector<float> download_f32(const float* dev, std::size_t n) {
    std::vector<float> v(n);
    if (cudaMemcpy(v.data(), dev, n * 4, cudaMemcpyDeviceToHost) != cudaSuccess) ADD_FAILURE() << "cudaMemcpy";
    return v;
}

}  // namespace
#endif

// ---------------------------------------------------------------- kernels

TEST(VisionGpuKernels, LayerNormMatchesCpu) {
    REQUIRE_GPU();
#if CADMATE_HAVE_CUDA
    for (const LmType t : {LmType::f32, LmType::bf16})
        for (const auto& [rows, n] : {std::pair{5, 32}, std::pair{7, 1000}, std::pair{3, 4096}, std::pair{2, 33}, std::pair{1, 1}}) {
            auto x = randn(std::size_t(rows) * n, 1, 2.0f);
            for (float& v : x) v += 3.0f;  // a mean far from 0: the two-pass variance matters
            const auto w = randn(n, 2), b = randn(n, 3);
            std::vector<float> want(x.size());
            model::cpu::layer_norm(x.data(), want.data(), rows, n, w.data(), b.data(), 1e-6);
            DeviceBuffer dx = DeviceBuffer::from(x), dw = DeviceBuffer::from(w), db = DeviceBuffer::from(b), dy(x.size() * 4);
            gpu::vision_layer_norm(dx.as<float>(), rows, n, dw.as<float>(), db.as<float>(), 1e-6f, dy.data(), t, nullptr);
            const auto got = download_typed(dy, x.size(), t);
            const std::string what = std::string(type_name(t)) + " " + std::to_string(rows) + "x" + std::to_string(n);
            if (t == LmType::f32) expect_close(got, want, 0.0, 2e-5, what);
            else expect_close(got, want, 4e-3, 1e-4, what);  // bf16 output: 8 mantissa bits
        }
    EXPECT_THROW(gpu::vision_layer_norm(nullptr, 1, 0, nullptr, nullptr, 1e-6f, nullptr, LmType::f32, nullptr),
                 std::runtime_error);
#endif
}

TEST(VisionGpuKernels, BiasGeluMatchesCpu) {
    REQUIRE_GPU();
#if CADMATE_HAVE_CUDA
    for (const gpu::VisionGelu kind : {gpu::VisionGelu::tanh, gpu::VisionGelu::erf})
        for (const LmType t : {LmType::f32, LmType::bf16})
            for (const auto& [rows, n] : {std::pair{3, 100}, std::pair{2, 4096}, std::pair{1, 31}, std::pair{4, 5}}) {
                const auto y = randn(std::size_t(rows) * n, 4, 3.0f), b = randn(n, 5);
                std::vector<float> want(y.size());
                for (std::size_t k = 0; k < y.size(); ++k) want[k] = y[k] + b[k % n];
                if (kind == gpu::VisionGelu::tanh) model::cpu::gelu_tanh(want.data(), want.size());
                else model::cpu::gelu_erf(want.data(), want.size());
                DeviceBuffer dy = DeviceBuffer::from(y), db = DeviceBuffer::from(b), dout(y.size() * 4);
                gpu::vision_bias_gelu(dy.as<float>(), db.as<float>(), rows, n, kind, dout.data(), t, nullptr);
                const auto got = download_typed(dout, y.size(), t);
                const std::string what = std::string(kind == gpu::VisionGelu::tanh ? "tanh " : "erf ") + type_name(t) +
                                         " " + std::to_string(rows) + "x" + std::to_string(n);
                if (t == LmType::f32) expect_close(got, want, 2e-6, 2e-6, what);
                else expect_close(got, want, 4e-3, 1e-5, what);
            }
#endif
}

TEST(VisionGpuKernels, BiasResidualAndPositionsMatchCpu) {
    REQUIRE_GPU();
#if CADMATE_HAVE_CUDA
    {
        const int rows = 7, n = 300;
        const auto x = randn(rows * n, 6), y = randn(rows * n, 7), b = randn(n, 8);
        std::vector<float> want(x.size());
        for (std::size_t k = 0; k < x.size(); ++k) want[k] = x[k] + (y[k] + b[k % n]);  // the CPU's x += (dot + bias)
        DeviceBuffer dx = DeviceBuffer::from(x), dy = DeviceBuffer::from(y), db = DeviceBuffer::from(b);
        gpu::vision_bias_residual(dx.as<float>(), dy.as<float>(), db.as<float>(), rows, n, nullptr);
        expect_close(download_typed(dx, x.size(), LmType::f32), want, 0.0, 1e-6, "bias + residual");
    }
    // Patch bias + the interpolated position table of a 4 x 4 table, grids of two shapes
    // (one of two frames), as the CPU encoder adds them.
    const int side = 4, H = 40, m = 2;
    const std::vector<GridThw> grids = {{1, 6, 10}, {2, 4, 8}};
    std::vector<int> rows_i;
    std::vector<float> w_f;
    for (const GridThw& g : grids)
        for (const model::PosTaps& tp : model::vision_pos_taps(g, side, m)) {
            rows_i.insert(rows_i.end(), tp.row.begin(), tp.row.end());
            w_f.insert(w_f.end(), tp.weight.begin(), tp.weight.end());
        }
    const int N = static_cast<int>(rows_i.size() / 4);
    ASSERT_EQ(N, 60 + 64);
    const auto x = randn(std::size_t(N) * H, 9), b = randn(H, 10), table = randn(side * side * H, 11);
    std::vector<float> want(x.size());
    for (int r = 0; r < N; ++r)
        for (int j = 0; j < H; ++j) {
            float p = 0;
            for (int k = 0; k < 4; ++k) p += table[std::size_t(rows_i[4 * r + k]) * H + j] * w_f[4 * r + k];
            want[std::size_t(r) * H + j] = (x[std::size_t(r) * H + j] + b[j]) + p;
        }
    DeviceBuffer dx = DeviceBuffer::from(x), db = DeviceBuffer::from(b), dt = DeviceBuffer::from(table),
                 dr = DeviceBuffer::from(rows_i), dw = DeviceBuffer::from(w_f);
    gpu::vision_add_bias_pos(dx.as<float>(), db.as<float>(), dt.as<float>(), dr.as<int>(), dw.as<float>(), N, H, nullptr);
    expect_close(download_typed(dx, x.size(), LmType::f32), want, 1e-6, 1e-5, "bias + positions");
#endif
}

TEST(VisionGpuKernels, BiasRopeMatchesCpu) {
    REQUIRE_GPU();
#if CADMATE_HAVE_CUDA
    // Rows and columns up to 39 (angles up to 39 rad), q, k and v of every head.
    const std::vector<GridThw> grids = {{1, 6, 10}, {1, 2, 40}, {2, 4, 4}};
    std::vector<int> coords;
    for (const GridThw& g : grids)
        for (const auto& [r, c] : model::vision_patch_coords(g, 2)) coords.insert(coords.end(), {r, c});
    const int N = static_cast<int>(coords.size() / 2), positions = 40;
    for (const auto& [NH, D] : {std::pair{2, 16}, std::pair{3, 72}, std::pair{1, 128}})
        for (const LmType t : {LmType::f32, LmType::bf16}) {
            const int W = 3 * NH * D;
            const auto qkv = randn(std::size_t(N) * W, 12, 2.0f), bias = randn(W, 13);
            const auto inv = model::cpu::rope_inv_freq(D / 2, 10000.0);
            const gpu::VisionRopeTables tab = gpu::vision_rope_tables(positions, inv);
            ASSERT_EQ(tab.quarter, D / 4);
            std::vector<float> want(qkv.size());
            for (int r = 0; r < N; ++r) {
                float* row = &want[std::size_t(r) * W];
                for (int k = 0; k < W; ++k) row[k] = qkv[std::size_t(r) * W + k] + bias[k];
                for (int h = 0; h < 2 * NH; ++h) model::vision_rope(row + h * D, D, coords[2 * r], coords[2 * r + 1], inv);
            }
            DeviceBuffer dq = DeviceBuffer::from(qkv), db = DeviceBuffer::from(bias), dc = DeviceBuffer::from(coords),
                         dcos = DeviceBuffer::from(tab.cos), dsin = DeviceBuffer::from(tab.sin), dout(qkv.size() * 4);
            gpu::vision_bias_rope(dq.as<float>(), db.as<float>(), N, NH, D, dc.as<int>(), dcos.as<float>(),
                                  dsin.as<float>(), dout.data(), t, nullptr);
            const auto got = download_typed(dout, qkv.size(), t);
            const std::string what = std::string(type_name(t)) + " heads " + std::to_string(NH) + " D " + std::to_string(D);
            if (t == LmType::f32) expect_close(got, want, 0.0, 2e-5, what);
            else expect_close(got, want, 4e-3, 1e-5, what);
        }
#endif
}

TEST(VisionGpuKernels, SegmentAttentionMatchesCpu) {
    REQUIRE_GPU();
#if CADMATE_HAVE_CUDA
    // Rows a tile by head_dim, by hand from the kernel's shapes (128 threads, 1, 2 or 4 a row).
    EXPECT_EQ(gpu::vision_attention_rows_per_tile(16), 128);
    EXPECT_EQ(gpu::vision_attention_rows_per_tile(64), 128);
    EXPECT_EQ(gpu::vision_attention_rows_per_tile(72), 64);
    EXPECT_EQ(gpu::vision_attention_rows_per_tile(128), 64);
    EXPECT_EQ(gpu::vision_attention_rows_per_tile(256), 32);
    // Frames of 70, 1 and 130 rows: partial query tiles and key chunks, a segment over two
    // or more tiles, and one that attends only to itself. Every head_dim shape, padded ones
    // (20, 36, 200) included.
    const std::vector<model::cpu::Segment> segs = {{0, 70}, {70, 1}, {71, 130}};
    const int rows = 201;
    for (const LmType t : {LmType::f32, LmType::bf16})
        for (const auto& [NH, D] : {std::pair{2, 16}, std::pair{1, 20}, std::pair{1, 36}, std::pair{3, 64}, std::pair{2, 72},
                                    std::pair{1, 128}, std::pair{1, 200}, std::pair{2, 256}}) {
            const int H = NH * D;
            auto qkv = randn(std::size_t(rows) * 3 * H, 14, 1.5f);
            if (t == LmType::bf16)
                for (float& v : qkv) v = bf16_round(v);
            const float scale = 1.0f / std::sqrt(float(D));
            std::vector<float> want(std::size_t(rows) * H);
            model::cpu::segment_attention(qkv.data(), want.data(), NH, D, segs, scale);
            const std::vector<int> tiles = gpu::vision_attention_tiles(segs, D);
            const int bq = gpu::vision_attention_rows_per_tile(D);
            ASSERT_EQ(tiles.size(), 3u * ((70 + bq - 1) / bq + 1 + (130 + bq - 1) / bq));
            DeviceBuffer dq = upload_typed(qkv, t), dt = DeviceBuffer::from(tiles), dout(want.size() * 4);
            gpu::vision_segment_attention(dq.data(), t, NH, D, dt.as<int>(), static_cast<int>(tiles.size() / 3), scale,
                                          dout.data(), nullptr);
            const auto got = download_typed(dout, want.size(), t);
            const std::string what = std::string(type_name(t)) + " heads " + std::to_string(NH) + " D " + std::to_string(D);
            if (t == LmType::f32) {
                expect_close(got, want, 0.0, 2e-5, what);
                // The one-row frame's output is its own value row, exactly (weight e^0 / 1).
                for (int e = 0; e < H; ++e) ASSERT_EQ(got[std::size_t(70) * H + e], qkv[std::size_t(70) * 3 * H + 2 * H + e]) << what;
            } else {
                expect_close(got, want, 4e-3, 1e-4, what);
            }
        }
    // A long frame (1500 patches, 47 key chunks) beside a short one.
    {
        const int NH = 2, D = 64, H = NH * D, n = 1537;
        const std::vector<model::cpu::Segment> long_segs = {{0, 1500}, {1500, 37}};
        const auto qkv = randn(std::size_t(n) * 3 * H, 15);
        const float scale = 1.0f / std::sqrt(float(D));
        std::vector<float> want(std::size_t(n) * H);
        model::cpu::segment_attention(qkv.data(), want.data(), NH, D, long_segs, scale);
        const std::vector<int> tiles = gpu::vision_attention_tiles(long_segs, D);
        DeviceBuffer dq = DeviceBuffer::from(qkv), dt = DeviceBuffer::from(tiles), dout(want.size() * 4);
        gpu::vision_segment_attention(dq.data(), LmType::f32, NH, D, dt.as<int>(), static_cast<int>(tiles.size() / 3),
                                      scale, dout.data(), nullptr);
        expect_close(download_typed(dout, want.size(), LmType::f32), want, 0.0, 2e-5, "1500 + 37 rows");
    }
    for (const int D : {18, 0, 260})
        EXPECT_THROW(gpu::vision_segment_attention(nullptr, LmType::f32, 1, D, nullptr, 1, 1.0f, nullptr, nullptr),
                     std::runtime_error)
            << D;
#endif
}

// ---------------------------------------------------------------- the encoder

TEST(VisionGpu, Fp32MatchesTransformersGoldenAndTheCpu) {
    REQUIRE_GPU();
#if CADMATE_HAVE_CUDA
    const Fixture& fx = fixture();
    const model::Qwen3VLVisionCpu cpu(fx.weights);
    gpu::Qwen3VLVisionGpu enc(fx.weights, LmType::f32);
    std::vector<float> all_pv, all_embeds;
    std::vector<std::vector<float>> all_ds(2);
    std::vector<GridThw> all_grids;
    for (const auto& im : fx.golden.at("images")) {
        const GridThw g = vl_test::grid_of(im);
        const std::vector<float> pv = vl_test::floats2d(im["pixel_values"]);
        const model::VisionOutput out = enc.forward(pv, std::span(&g, 1));
        const auto [de, dd] = vl_test::expect_golden_features(out, im, g);
        if (out.deepstack.size() != im["deepstack"].size()) return;  // reported; the rest needs the same layout
        const model::VisionOutput c = cpu.forward(pv, std::span(&g, 1));
        double dc = max_abs_diff(out.embeds, c.embeds);
        for (std::size_t k = 0; k < c.deepstack.size(); ++k) dc = std::max(dc, max_abs_diff(out.deepstack[k], c.deepstack[k]));
        EXPECT_LT(dc, 2e-5) << im["file"];
        std::printf("%s: GPU fp32 vs transformers: embeds max |diff| %.3g, deepstack %.3g; vs the CPU encoder %.3g\n",
                    im["file"].get<std::string>().c_str(), de, dd, dc);
        all_pv.insert(all_pv.end(), pv.begin(), pv.end());
        all_grids.push_back(g);
        const auto e = vl_test::floats2d(im["embeds"]);
        all_embeds.insert(all_embeds.end(), e.begin(), e.end());
        for (std::size_t k = 0; k < 2; ++k) {
            const auto d = vl_test::floats2d(im["deepstack"][k]);
            all_ds[k].insert(all_ds[k].end(), d.begin(), d.end());
        }
    }
    // The three images (16, 24 and 16 patches) in one call: three attention segments.
    const model::VisionOutput joint = enc.forward(all_pv, all_grids);
    EXPECT_EQ(joint.tokens_per_image, (std::vector<int>{4, 6, 4}));
    EXPECT_LT(max_abs_diff(joint.embeds, all_embeds), 1e-4);
    for (std::size_t k = 0; k < 2; ++k) EXPECT_LT(max_abs_diff(joint.deepstack[k], all_ds[k]), 1e-4) << k;
    // The device-resident outputs are the same numbers.
    const gpu::VisionDeviceOutput dev = enc.forward_device(all_pv, all_grids);
    EXPECT_EQ(dev.tokens(), 14);
    EXPECT_EQ(dev.out_hidden, 64);
    ASSERT_EQ(dev.deepstack.size(), 2u);
    EXPECT_LT(max_abs_diff(download_f32(dev.embeds, 14 * 64), joint.embeds), 1e-6);
    for (std::size_t k = 0; k < 2; ++k)
        EXPECT_LT(max_abs_diff(download_f32(dev.deepstack[k], 14 * 64), joint.deepstack[k]), 1e-6) << k;
#endif
}

TEST(VisionGpu, Fp32MatchesTheCpuOnLargerAndTwoFrameGrids) {
    REQUIRE_GPU();
#if CADMATE_HAVE_CUDA
    // 784 patches (a 448 x 448 image: 7 query tiles of the head_dim-16 kernel, 25 key chunks)
    // and a two-frame grid (two segments of 96), with the fixture's weights.
    const Fixture& fx = fixture();
    const model::Qwen3VLVisionCpu cpu(fx.weights);
    gpu::Qwen3VLVisionGpu enc(fx.weights, LmType::f32);
    const std::vector<GridThw> grids = {{1, 28, 28}, {2, 8, 12}};
    const auto pv = randn(std::size_t(784 + 192) * fx.vision.patch_dim(), 16);
    const model::VisionOutput a = enc.forward(pv, grids), b = cpu.forward(pv, grids);
    EXPECT_EQ(a.tokens_per_image, b.tokens_per_image);
    const double scale = std::max(1.0, max_abs(b.embeds));
    double d = max_abs_diff(a.embeds, b.embeds);
    ASSERT_EQ(a.deepstack.size(), b.deepstack.size());
    for (std::size_t k = 0; k < a.deepstack.size(); ++k) d = std::max(d, max_abs_diff(a.deepstack[k], b.deepstack[k]));
    EXPECT_LT(d, 1e-4 * scale);
    std::printf("976 patches: GPU fp32 vs CPU max |diff| %.3g (max |embed| %.3g)\n", d, max_abs(b.embeds));
#endif
}

TEST(VisionGpu, Bf16StaysNearFp32) {
    REQUIRE_GPU();
#if CADMATE_HAVE_CUDA
    const Fixture& fx = fixture();
    gpu::Qwen3VLVisionGpu a(fx.weights, LmType::f32), b(fx.weights, LmType::bf16);
    EXPECT_EQ(b.dtype(), LmType::bf16);
    std::vector<float> pv;
    std::vector<GridThw> grids;
    for (const auto& im : fx.golden.at("images")) {
        const auto p = vl_test::floats2d(im["pixel_values"]);
        pv.insert(pv.end(), p.begin(), p.end());
        grids.push_back(vl_test::grid_of(im));
    }
    const model::VisionOutput x = a.forward(pv, grids), y = b.forward(pv, grids);
    // bf16 keeps 8 mantissa bits: a few 1e-3 relative per rounding, through 3 blocks and a merger.
    std::vector<std::pair<const std::vector<float>*, const std::vector<float>*>> pairs = {{&x.embeds, &y.embeds}};
    for (std::size_t k = 0; k < x.deepstack.size(); ++k) pairs.push_back({&x.deepstack[k], &y.deepstack[k]});
    for (const auto& [p, q] : pairs) {
        const double scale = max_abs(*p), d = max_abs_diff(*p, *q);
        EXPECT_LT(d, 0.05 * scale + 1e-3);
        EXPECT_GT(d, 0.0);  // it did run in bf16
        std::printf("bf16 vs fp32: max |diff| %.3g = %.2f%% of max |value| %.3g\n", d, 100 * d / scale, scale);
    }
#endif
}

TEST(VisionGpu, RandomWeightsRunAtTheirShape) {
    REQUIRE_GPU();
#if CADMATE_HAVE_CUDA
    model::Qwen3VLVisionConfig c;
    c.depth = 2, c.hidden_size = 64, c.num_heads = 4, c.intermediate_size = 128, c.out_hidden_size = 48;
    c.num_position_embeddings = 16, c.deepstack_visual_indexes = {1, 0};
    const std::vector<GridThw> grids = {{1, 8, 8}, {1, 4, 6}};
    const auto pv = randn(std::size_t(64 + 24) * c.patch_dim(), 17);
    for (const LmType t : {LmType::f32, LmType::bf16}) {
        auto enc = gpu::Qwen3VLVisionGpu::random(c, t, 3);
        const std::size_t tb = t == LmType::f32 ? 4 : 2;
        const std::size_t typed = 64 * std::size_t(c.patch_dim()) + 2 * (3 * 64 * 64 + 64 * 64 + 2 * 64 * 128) +
                                  3 * (256 * 256 + 48 * 256);
        EXPECT_GT(enc->weight_bytes(), typed * tb);  // plus the fp32 norms, biases and table
        enc->set_profiling(true);
        const model::VisionOutput o = enc->forward(pv, grids);
        const gpu::Qwen3VLVisionGpu::Profile p = enc->profile();
        EXPECT_EQ(p.forwards, 1);
        EXPECT_GT(p.gemm_ms, 0.0);
        EXPECT_GT(p.attention_ms, 0.0);
        EXPECT_EQ(o.tokens_per_image, (std::vector<int>{16, 6}));
        ASSERT_EQ(o.embeds.size(), 22u * 48);
        ASSERT_EQ(o.deepstack.size(), 2u);
        for (const auto* v : {&o.embeds, &o.deepstack[0], &o.deepstack[1]}) {
            ASSERT_EQ(v->size(), 22u * 48);
            for (float e : *v) ASSERT_TRUE(std::isfinite(e));
            EXPECT_GT(max_abs(*v), 0.0);
        }
    }
#endif
}

TEST(VisionGpu, BadInputsAreErrors) {
    REQUIRE_GPU();
#if CADMATE_HAVE_CUDA
    const Fixture& fx = fixture();
    gpu::Qwen3VLVisionGpu enc(fx.weights, LmType::f32);
    const int P = fx.vision.patch_dim();
    const std::vector<float> pv(std::size_t(16) * P, 0.0f);
    const GridThw ok{1, 4, 4}, odd{1, 4, 3}, zero{0, 4, 4};
    expect_model_error([&] { enc.forward(std::span(pv).first(std::size_t(P) * 15), std::span(&ok, 1)); }, {"pixel_values"});
    expect_model_error([&] { enc.forward(pv, std::span(&odd, 1)); }, {"grid_thw", "spatial_merge_size"});
    expect_model_error([&] { enc.forward(pv, std::span(&zero, 1)); }, {"grid_thw"});
    expect_model_error([&] { enc.forward(pv, {}); }, {"no images"});
    expect_model_error([&] { enc.forward_device(pv, {}); }, {"no images"});
    // Still usable after the refusals.
    const auto pv2 = randn(pv.size(), 18);
    const model::VisionOutput a = enc.forward(pv2, std::span(&ok, 1));
    const model::VisionOutput b = model::Qwen3VLVisionCpu(fx.weights).forward(pv2, std::span(&ok, 1));
    EXPECT_LT(max_abs_diff(a.embeds, b.embeds), 2e-5);
    // Bad weights and shapes the kernels cannot take.
    auto w = fx.weights;
    w.blocks[1].qkv_b.pop_back();
    expect_model_error([&] { gpu::Qwen3VLVisionGpu bad(w, LmType::f32); }, {"blocks.1.attn.qkv.bias"});
    w = fx.weights;
    w.deepstack.pop_back();
    expect_model_error([&] { gpu::Qwen3VLVisionGpu bad(w, LmType::bf16); }, {"deepstack"});
    model::Qwen3VLVisionConfig c = fx.vision;
    c.hidden_size = 36;  // head_dim 18
    expect_model_error([&] { gpu::Qwen3VLVisionGpu::random(c, LmType::bf16, 1); }, {"head_dim 18"});
    c = fx.vision;
    c.num_position_embeddings = 15;
    expect_model_error([&] { gpu::Qwen3VLVisionGpu::random(c, LmType::bf16, 1); }, {"num_position_embeddings"});
#endif
}
