// The CUDA Qwen3 forward against its CPU twins (issue 8): each kernel on random inputs
// (RMSNorm, q/k norm + RoPE + cache write, paged GQA attention, SwiGLU, greedy argmax)
// against the CPU functions or a brute-force reference; the whole forward in fp32 against
// transformers' golden logits (1e-4) and greedy tokens; forks of a paged cache against
// sequences prefilled from scratch; bf16 near fp32. Skipped with a message without a GPU.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <random>

#include "device/device_select.hpp"
#include "gpu_test_util.hpp"
#include "model/checkpoint/qwen3vl_config.hpp"
#include "model/checkpoint/read_text.hpp"
#include "model/common/model_error.hpp"
#include "model/generate/generate.hpp"
#include "model/qwen3/kernels.hpp"
#include "model/qwen3/paged_kv.hpp"
#include "model/qwen3/shared_prefix_plan.hpp"
#include "model/sampling/sampler.hpp"

#include <algorithm>
#include <numeric>
#include <set>
#include "model_test_util.hpp"
#include "vl_test_util.hpp"

#if CADMATE_HAVE_CUDA
#include "kernels/common/device_buffer.hpp"
#include "kernels/model/lm_kernels.hpp"
#include "kernels/model/qwen3_gpu.hpp"
#include "kernels/model/qwen3vl_gpu_backend.hpp"
#endif

using namespace cadmate;
using test::max_abs_diff;
using test::randn;

#if CADMATE_HAVE_CUDA
using gpu::DeviceBuffer;
using gpu::LmType;
using test::bf16_round;
using test::upload_typed;

namespace {
std::vector<float> download_f32(const DeviceBuffer& b, std::size_t n) {
    std::vector<float> v(n);
    b.download(v.data(), n * 4);
    return v;
}

// n values of type t (fp32 or bf16) as fp32.
std::vector<float> download_typed(const DeviceBuffer& b, std::size_t n, LmType t) {
    if (t == LmType::f32) return download_f32(b, n);
    std::vector<std::uint16_t> raw(n);
    b.download(raw.data(), n * 2);
    std::vector<float> out(n);
    for (std::size_t i = 0; i < n; ++i) {
        const std::uint32_t u = std::uint32_t(raw[i]) << 16;
        std::memcpy(&out[i], &u, 4);
    }
    return out;
}

// Causal GQA attention over a paged cache in double, straight from the definition (softmax
// of q.k / sqrt(D) over [0, len[r]), then the weighted values): [R][NH][D].
std::vector<double> brute_attention(const std::vector<float>& q, const std::vector<float>& kc,
                                    const std::vector<float>& vc, const std::vector<int>& pages,
                                    const std::vector<int>& off, const std::vector<int>& len, int page, int NH, int NKV,
                                    int D) {
    const int R = static_cast<int>(len.size()), KD = NKV * D;
    std::vector<double> out(static_cast<std::size_t>(R) * NH * D);
    for (int r = 0; r < R; ++r)
        for (int h = 0; h < NH; ++h) {
            const int kvh = h / (NH / NKV);
            std::vector<double> s(len[r]);
            double mx = -1e300;
            for (int p = 0; p < len[r]; ++p) {
                const int sl = pages[off[r] + p / page] * page + p % page;
                double dot = 0;
                for (int i = 0; i < D; ++i) dot += double(q[(r * NH + h) * D + i]) * kc[sl * KD + kvh * D + i];
                s[p] = dot / std::sqrt(double(D));
                mx = std::max(mx, s[p]);
            }
            double sum = 0;
            for (auto& x : s) sum += (x = std::exp(x - mx));
            for (int i = 0; i < D; ++i) {
                double o = 0;
                for (int p = 0; p < len[r]; ++p) {
                    const int sl = pages[off[r] + p / page] * page + p % page;
                    o += s[p] / sum * vc[sl * KD + kvh * D + i];
                }
                out[(static_cast<std::size_t>(r) * NH + h) * D + i] = o;
            }
        }
    return out;
}
}  // namespace
#endif

TEST(Qwen3GpuKernels, RmsNormMatchesCpu) {
    REQUIRE_GPU();
#if CADMATE_HAVE_CUDA
    const int R = 5, H = 300;
    const auto x = randn(R * H, 1), w = randn(H, 2);
    std::vector<float> want(x.size());
    model::cpu::rms_norm_to(x.data(), want.data(), R, H, w.data(), 1e-6);
    DeviceBuffer dx = DeviceBuffer::from(x), dw = DeviceBuffer::from(w), dy(x.size() * 4);
    gpu::lm_rms_norm(dx.as<float>(), nullptr, R, H, dw.as<float>(), 1e-6f, dy.data(), LmType::f32, nullptr);
    EXPECT_LT(max_abs_diff(download_f32(dy, x.size()), want), 1e-5);
    // Row selection: rows {4, 1}.
    const std::vector<int> idx = {4, 1};
    DeviceBuffer di = DeviceBuffer::from(idx), dz(2 * H * 4);
    gpu::lm_rms_norm(dx.as<float>(), di.as<int>(), 2, H, dw.as<float>(), 1e-6f, dz.data(), LmType::f32, nullptr);
    const auto z = download_f32(dz, 2 * H);
    for (int i = 0; i < H; ++i) {
        EXPECT_NEAR(z[i], want[4 * H + i], 1e-5);
        EXPECT_NEAR(z[H + i], want[1 * H + i], 1e-5);
    }
#endif
}

TEST(Qwen3GpuKernels, QkNormRopeMatchesCpuAndWritesTheCache) {
    REQUIRE_GPU();
#if CADMATE_HAVE_CUDA
    // Plain RoPE (one position a row) and Qwen3-VL's interleaved MRoPE (t, h, w a row, the
    // frequency's axis from the table), against model/qwen3/kernels.hpp rope / mrope.
    for (const bool vl : {false, true}) {
        const int R = 3, NH = 4, NKV = 2, D = 64, W = (NH + 2 * NKV) * D, slots = 10;
        const auto qkv = randn(R * W, 3), qn = randn(D, 4), kn = randn(D, 5);
        const std::vector<int> pos1 = {0, 17, 3000}, slot = {7, 2, 9};
        const std::vector<std::array<int, 3>> pos3 = {{0, 0, 0}, {5, 9, 2}, {3000, 12, 2999}};
        const std::array<int, 3> section = {16, 8, 8};  // D / 2 frequencies
        std::vector<int> pos, axis;
        for (int r = 0; r < R; ++r)
            if (vl)
                pos.insert(pos.end(), pos3[r].begin(), pos3[r].end());
            else
                pos.push_back(pos1[r]);
        for (int j = 0; j < D / 2; ++j) axis.push_back(model::cpu::mrope_axis(j, section));
        const auto inv = model::cpu::rope_inv_freq(D, 1e6);
        DeviceBuffer dqkv = DeviceBuffer::from(qkv), dqn = DeviceBuffer::from(qn), dkn = DeviceBuffer::from(kn),
                     dpos = DeviceBuffer::from(pos), dslot = DeviceBuffer::from(slot), dinv = DeviceBuffer::from(inv),
                     daxis = DeviceBuffer::from(axis), dk(slots * NKV * D * 4), dv(slots * NKV * D * 4), dq(R * NH * D * 4);
        dk.fill_bytes(0, dk.bytes());
        dv.fill_bytes(0, dv.bytes());
        gpu::lm_qk_norm_rope(dqkv.as<float>(), nullptr, R, NH, NKV, D, dqn.as<float>(), dkn.as<float>(), 1e-6f,
                             dpos.as<int>(), vl ? 3 : 1, vl ? daxis.as<int>() : nullptr, dinv.as<float>(), dslot.as<int>(),
                             dk.data(), dv.data(), LmType::f32, dq.as<float>(), nullptr);
        const auto q = download_f32(dq, R * NH * D), k = download_f32(dk, slots * NKV * D), v = download_f32(dv, slots * NKV * D);
        for (int r = 0; r < R; ++r) {
            std::vector<float> qr(qkv.begin() + r * W, qkv.begin() + r * W + NH * D);
            std::vector<float> kr(qkv.begin() + r * W + NH * D, qkv.begin() + r * W + (NH + NKV) * D);
            model::cpu::rms_norm(qr.data(), NH, D, D, qn.data(), 1e-6);
            model::cpu::rms_norm(kr.data(), NKV, D, D, kn.data(), 1e-6);
            if (vl) {
                model::cpu::mrope(qr.data(), NH, D, pos3[r], inv, section);
                model::cpu::mrope(kr.data(), NKV, D, pos3[r], inv, section);
            } else {
                model::cpu::rope(qr.data(), NH, D, pos1[r], inv);
                model::cpu::rope(kr.data(), NKV, D, pos1[r], inv);
            }
            for (int i = 0; i < NH * D; ++i) EXPECT_NEAR(q[r * NH * D + i], qr[i], 2e-5) << r << " " << i << " vl " << vl;
            for (int i = 0; i < NKV * D; ++i) {
                EXPECT_NEAR(k[slot[r] * NKV * D + i], kr[i], 2e-5);
                EXPECT_EQ(v[slot[r] * NKV * D + i], qkv[r * W + (NH + NKV) * D + i]);
            }
        }
        EXPECT_EQ(k[0], 0.0f);  // slot 0 untouched
    }
#endif
}

TEST(Qwen3GpuKernels, PagedAttentionMatchesBruteForce) {
    REQUIRE_GPU();
#if CADMATE_HAVE_CUDA
    // Every shape in fp32 and bf16 (vector loads of 4..16 bytes a lane), unsplit and cut into
    // position chunks (some past a row's length, whose blocks must contribute nothing).
    for (const LmType t : {LmType::f32, LmType::bf16})
        for (const auto& [NH, NKV, D] : {std::tuple{8, 2, 128}, std::tuple{4, 4, 16}, std::tuple{16, 1, 64}})
            for (const auto& [splits, split_len] : {std::pair{1, 0}, std::pair{4, 4}, std::pair{2, 8}, std::pair{8, 2}}) {
                const int page = 4, pages_n = 12, slots = page * pages_n, KD = NKV * D;
                auto kc = randn(slots * KD, 6), vc = randn(slots * KD, 7);
                if (t == LmType::bf16)
                    for (auto* v : {&kc, &vc})
                        for (float& x : *v) x = bf16_round(x);
                // Two sequences with scattered pages; rows: seq 0 at lengths 1 and 9, seq 1 at 13.
                const std::vector<int> pages = {5, 2, 9, 0, 11, 3, 7, 1};  // seq 0: 5 2 9 | seq 1: 0 11 3 7 1
                const std::vector<int> off = {0, 0, 3}, len = {1, 9, 13};
                const int R = 3;
                const auto q = randn(R * NH * D, 8);
                DeviceBuffer dq = DeviceBuffer::from(q), dk = upload_typed(kc, t), dv = upload_typed(vc, t),
                             dp = DeviceBuffer::from(pages), doff = DeviceBuffer::from(off), dlen = DeviceBuffer::from(len),
                             dout(R * NH * D * 4), dwork(gpu::lm_attention_work_floats(R, NH, D, splits) * 4);
                gpu::LmAttentionSplit sp;
                if (splits > 1) sp = {splits, split_len, dwork.as<float>()};
                gpu::lm_attention(dq.as<float>(), dk.data(), dv.data(), t, dp.as<int>(), doff.as<int>(), dlen.as<int>(),
                                  page, R, NH, NKV, D, dout.data(), nullptr, sp);
                const std::vector<float> out = download_typed(dout, R * NH * D, t);
                const double tol = t == LmType::f32 ? 2e-5 : 1e-2;  // bf16 output: 8 mantissa bits
                const std::vector<double> want = brute_attention(q, kc, vc, pages, off, len, page, NH, NKV, D);
                for (std::size_t i = 0; i < want.size(); ++i)
                    ASSERT_NEAR(out[i], want[i], tol * std::max(1.0, std::abs(want[i])))
                        << NH << "/" << NKV << "/" << D << " at " << i << " splits " << splits << " bf16 "
                        << (t == LmType::bf16);
            }
    // The split policy: few rows on many SMs split into power-of-two chunk counts; a full GPU
    // or a short context does not; a small workspace doubles the chunk length instead.
    float dummy = 0;
    const std::size_t big = std::size_t(1) << 30;
    const int C = gpu::kLmAttentionSplitChunk;
    const auto a = gpu::lm_attention_split(1, 8, 16 * C, 132, &dummy, big, 32, 128);
    EXPECT_EQ(a.splits, 16);
    EXPECT_EQ(a.split_len, C);
    EXPECT_EQ(gpu::lm_attention_split(1, 8, 16 * C + 1, 132, &dummy, big, 32, 128).splits, 32);
    EXPECT_EQ(gpu::lm_attention_split(64, 8, 4096, 132, &dummy, big, 32, 128).splits, 1);
    EXPECT_EQ(gpu::lm_attention_split(1, 8, C, 132, &dummy, big, 32, 128).splits, 1);
    EXPECT_EQ(gpu::lm_attention_split(1, 8, C + 1, 132, &dummy, big, 32, 128).splits, 2);
    const auto c = gpu::lm_attention_split(1, 8, 4096, 132, &dummy, gpu::lm_attention_work_floats(1, 32, 128, 16), 32, 128);
    EXPECT_EQ(c.splits, 16);
    EXPECT_EQ(c.split_len, 256);
#endif
}

TEST(Qwen3GpuKernels, SharedPrefixAttentionMatchesBruteForce) {
    REQUIRE_GPU();
#if CADMATE_HAVE_CUDA
    // A decode step as generation makes it, from the paged cache's own forks: a 13-token
    // prompt forked into 9 samples (more than a block holds for G >= 4), an 8-token one into
    // 3, a 3-token one (no full page: nothing shared) into 2, an unrelated sequence in two
    // rows (prefill-like); samples ahead by 0..5 tokens of their own. Every grouping shape
    // (G = 1..16 query heads a kv head, head_dim 16..128 incl. 24 and 40, whose lanes are
    // partly idle), fp32 and bf16, against the definition and against lm_attention; bf16 at
    // head_dim 128 both on tensor cores (lm_attention_shared_mma.cu) and on the CUDA cores.
    struct Restore {
        ~Restore() { gpu::lm_shared_attention_tensor_cores() = true; }
    } restore;
    for (const bool tc : {true, false})
    for (const LmType t : {LmType::f32, LmType::bf16})
        for (const auto& [NH, NKV, D] : {std::tuple{8, 2, 128}, std::tuple{32, 8, 128}, std::tuple{4, 4, 128},
                                         std::tuple{16, 1, 128}, std::tuple{4, 4, 16}, std::tuple{16, 1, 64},
                                         std::tuple{6, 3, 24}, std::tuple{8, 1, 40}}) {
            if (!tc && !(t == LmType::bf16 && D == 128)) continue;  // the same run as with tc
            gpu::lm_shared_attention_tensor_cores() = tc;
            ASSERT_TRUE(gpu::lm_shared_attention_supports(NH, NKV, D));
            const int page = 4, rb = gpu::lm_shared_attention_rows_per_block(NH, NKV);
            model::PagedKvBook book(256, page);
            std::vector<int> seqs;
            std::mt19937 rng(11);
            for (const auto& [n, k] : {std::pair{13, 9}, std::pair{8, 3}, std::pair{3, 2}}) {
                const int base = book.create();
                for (int i = 0; i < n; ++i) book.append(base);
                std::vector<model::PageCopy> copies;
                std::vector<int> group = {base};
                for (int j = 1; j < k; ++j) group.push_back(book.fork(base, &copies));
                for (int q : group)
                    for (int e = static_cast<int>(rng() % 6); e > 0; --e) book.append(q);
                seqs.insert(seqs.end(), group.begin(), group.end());
            }
            const int lone = book.create();
            for (int i = 0; i < 6; ++i) book.append(lone);
            seqs.push_back(lone);
            seqs.push_back(lone);
            std::vector<int> lens;
            for (int q : seqs) {
                book.append(q);
                lens.push_back(book.length(q));
            }
            const model::StepPages step = model::step_pages(book, seqs, lens);
            const std::vector<int>&pages = step.pages, &off = step.page_off, &len = step.len;
            const model::SharedPrefixPlan plan = model::plan_shared_prefix(pages, off, len, page, rb);
            ASSERT_GT(plan.shared_reads_saved, 0);
            const int R = static_cast<int>(seqs.size()), slots = 256 * page, KD = NKV * D;
            auto kc = randn(slots * KD, 12), vc = randn(slots * KD, 13);
            if (t == LmType::bf16)
                for (auto* v : {&kc, &vc})
                    for (float& x : *v) x = bf16_round(x);
            const auto q = randn(R * NH * D, 14);
            std::vector<int> table = plan.block_rows;
            table.insert(table.end(), plan.block_prefix.begin(), plan.block_prefix.end());
            DeviceBuffer dq = DeviceBuffer::from(q), dk = upload_typed(kc, t), dv = upload_typed(vc, t),
                         dp = DeviceBuffer::from(pages), doff = DeviceBuffer::from(off), dlen = DeviceBuffer::from(len),
                         dtab = DeviceBuffer::from(table), dout(R * NH * D * 4), dref(R * NH * D * 4);
            gpu::lm_attention_shared(dq.as<float>(), dk.data(), dv.data(), t, dp.as<int>(), doff.as<int>(),
                                     dlen.as<int>(), page, NH, NKV, D, dtab.as<int>(),
                                     dtab.as<int>() + plan.blocks() * rb, plan.blocks(), dout.data(), nullptr);
            gpu::lm_attention(dq.as<float>(), dk.data(), dv.data(), t, dp.as<int>(), doff.as<int>(), dlen.as<int>(), page,
                              R, NH, NKV, D, dref.data(), nullptr);
            const std::vector<float> out = download_typed(dout, R * NH * D, t), ref = download_typed(dref, R * NH * D, t);
            const std::vector<double> want = brute_attention(q, kc, vc, pages, off, len, page, NH, NKV, D);
            const double tol = t == LmType::f32 ? 2e-5 : 1e-2;
            for (std::size_t i = 0; i < want.size(); ++i) {
                ASSERT_NEAR(out[i], want[i], tol * std::max(1.0, std::abs(want[i])))
                    << NH << "/" << NKV << "/" << D << " row " << i / (NH * D) << " bf16 " << (t == LmType::bf16)
                    << " tensor cores " << tc;
                if (t == LmType::f32) ASSERT_NEAR(out[i], ref[i], 1e-5 * std::max(1.0f, std::abs(ref[i])));
            }
        }
#endif
}

TEST(Qwen3GpuKernels, GemvMatchesCpuLinear) {
    REQUIRE_GPU();
#if CADMATE_HAVE_CUDA
    // Vector path (rows of a multiple of 16 bytes) and scalar path (in = 100 in bf16), beta 0
    // and 1 (the residual add), every row count the decode path uses.
    for (const LmType t : {LmType::f32, LmType::bf16})
        for (const auto& [out, in] : {std::pair{37, 64}, std::pair{1000, 4096}, std::pair{5, 100}, std::pair{300, 12288}})
            for (const int rows : {1, 2, 3, 5, 8})
                for (const float beta : {0.0f, 1.0f}) {
                    auto w = randn(std::size_t(out) * in, 11, 0.05f), x = randn(std::size_t(rows) * in, 12);
                    const auto y0 = randn(std::size_t(rows) * out, 13);
                    if (t == LmType::bf16)
                        for (auto* v : {&w, &x})
                            for (float& e : *v) e = bf16_round(e);
                    std::vector<float> want(std::size_t(rows) * out);
                    model::cpu::linear(x.data(), rows, in, w.data(), out, nullptr, want.data());
                    DeviceBuffer dw = upload_typed(w, t), dx = upload_typed(x, t), dy = DeviceBuffer::from(y0);
                    gpu::lm_gemv(dw.data(), dx.data(), t, rows, out, in, beta, dy.as<float>(), nullptr);
                    const auto got = download_f32(dy, want.size());
                    for (int r = 0; r < rows; ++r)
                        for (int o = 0; o < out; ++o) {
                            const std::size_t k = std::size_t(r) * out + o;
                            double mag = 0;  // the rounding scale: sum |w x|
                            for (int i = 0; i < in; ++i) mag += std::abs(double(w[std::size_t(o) * in + i]) * x[std::size_t(r) * in + i]);
                            const double expect = want[k] + beta * y0[k];
                            ASSERT_NEAR(got[k], expect, 1e-5 * (mag + std::abs(y0[k])) + 1e-6)
                                << "bf16 " << (t == LmType::bf16) << " " << out << "x" << in << " rows " << rows << " beta " << beta;
                        }
                }
    EXPECT_THROW(gpu::lm_gemv(nullptr, nullptr, LmType::f32, 9, 4, 4, 0.0f, nullptr, nullptr), std::runtime_error);
#endif
}

TEST(Qwen3GpuKernels, GemvSwigluIsGemvThenSwiglu) {
    REQUIRE_GPU();
#if CADMATE_HAVE_CUDA
    // The decode path's fused gate|up + SwiGLU against the two kernels it replaces (bit for
    // bit: same dot products, same expression) and against the CPU's linear + swiglu; vector
    // and scalar paths, every decode row count.
    for (const LmType t : {LmType::f32, LmType::bf16})
        for (const auto& [I, in] : {std::pair{37, 64}, std::pair{300, 4096}, std::pair{5, 100}})
            for (const int rows : {1, 3, 8}) {
                auto w = randn(std::size_t(2 * I) * in, 21, 0.05f), x = randn(std::size_t(rows) * in, 22);
                if (t == LmType::bf16)
                    for (auto* v : {&w, &x})
                        for (float& e : *v) e = bf16_round(e);
                DeviceBuffer dw = upload_typed(w, t), dx = upload_typed(x, t), dgu(std::size_t(rows) * 2 * I * 4),
                             dref(std::size_t(rows) * I * 4), dact(std::size_t(rows) * I * 4);
                gpu::lm_gemv(dw.data(), dx.data(), t, rows, 2 * I, in, 0.0f, dgu.as<float>(), nullptr);
                gpu::lm_swiglu(dgu.as<float>(), rows, I, dref.data(), t, nullptr);
                gpu::lm_gemv_swiglu(dw.data(), dx.data(), t, rows, I, in, dact.data(), nullptr);
                const auto got = download_typed(dact, std::size_t(rows) * I, t),
                           ref = download_typed(dref, std::size_t(rows) * I, t);
                ASSERT_EQ(got, ref) << "bf16 " << (t == LmType::bf16) << " " << I << "x" << in << " rows " << rows;
                std::vector<float> gu(std::size_t(rows) * 2 * I);
                model::cpu::linear(x.data(), rows, in, w.data(), 2 * I, nullptr, gu.data());
                for (int r = 0; r < rows; ++r) {
                    std::vector<float> a(gu.begin() + r * 2 * I, gu.begin() + r * 2 * I + I),
                        b(gu.begin() + r * 2 * I + I, gu.begin() + (r + 1) * 2 * I);
                    model::cpu::swiglu(a.data(), b.data(), a.size());
                    for (int i = 0; i < I; ++i)
                        ASSERT_NEAR(got[std::size_t(r) * I + i], a[i], (t == LmType::f32 ? 1e-4 : 1e-2) * (1 + std::abs(a[i])));
                }
            }
    EXPECT_THROW(gpu::lm_gemv_swiglu(nullptr, nullptr, LmType::f32, 9, 4, 4, nullptr, nullptr), std::runtime_error);
#endif
}

TEST(Qwen3GpuKernels, SwigluAndArgmaxMatchCpu) {
    REQUIRE_GPU();
#if CADMATE_HAVE_CUDA
    const int R = 3, I = 1000;
    const auto gu = randn(R * 2 * I, 9, 3.0f);
    std::vector<float> want;
    for (int r = 0; r < R; ++r) {
        std::vector<float> a(gu.begin() + r * 2 * I, gu.begin() + r * 2 * I + I), b(gu.begin() + r * 2 * I + I, gu.begin() + (r + 1) * 2 * I);
        model::cpu::swiglu(a.data(), b.data(), a.size());
        want.insert(want.end(), a.begin(), a.end());
    }
    DeviceBuffer dgu = DeviceBuffer::from(gu), dout(R * I * 4);
    gpu::lm_swiglu(dgu.as<float>(), R, I, dout.data(), LmType::f32, nullptr);
    EXPECT_LT(max_abs_diff(download_f32(dout, R * I), want), 1e-5);

    const int V = 151936;
    auto logits = randn(R * V, 10, 2.0f);
    logits[1 * V + 77] = logits[1 * V + 5000] = 50.0f;  // a tie: the lower index wins
    DeviceBuffer dl = DeviceBuffer::from(logits), dt(R * 4), dlp(R * 4);
    gpu::lm_argmax(dl.as<float>(), R, V, dt.as<int>(), dlp.as<float>(), nullptr);
    std::vector<int> tok(R);
    std::vector<float> lp(R);
    dt.download(tok.data(), R * 4);
    dlp.download(lp.data(), R * 4);
    for (int r = 0; r < R; ++r) {
        const float* x = logits.data() + r * V;
        const int best = static_cast<int>(std::max_element(x, x + V) - x);
        double s = 0;
        for (int i = 0; i < V; ++i) s += std::exp(double(x[i]) - x[best]);
        EXPECT_EQ(tok[r], best);
        EXPECT_NEAR(lp[r], -std::log(s), 1e-4);
    }
    EXPECT_EQ(tok[1], 77);
#endif
}

#if CADMATE_HAVE_CUDA
namespace {
// The CPU sampler's kept set by brute force: descending logits (ties: lower id), top-k,
// then the smallest prefix reaching top_p of the renormalised mass.
std::set<int> kept_set(const float* x, int V, const model::SamplingParams& p, double* kept_mass) {
    std::vector<int> idx(V);
    std::iota(idx.begin(), idx.end(), 0);
    std::stable_sort(idx.begin(), idx.end(), [&](int a, int b) { return x[a] > x[b]; });
    const double mx = *std::max_element(x, x + V) / double(p.temperature);
    double z = 0;
    for (int i = 0; i < V; ++i) z += std::exp(x[i] / double(p.temperature) - mx);
    std::size_t keep = p.top_k > 0 ? std::min<std::size_t>(p.top_k, V) : V;
    double zk = 0;
    for (std::size_t i = 0; i < keep; ++i) zk += std::exp(x[idx[i]] / double(p.temperature) - mx);
    if (p.top_p < 1) {
        double cum = 0;
        std::size_t n = 0;
        while (n < keep) {
            cum += std::exp(x[idx[n]] / double(p.temperature) - mx) / zk;
            ++n;
            if (cum >= p.top_p) break;
        }
        keep = n;
    }
    double zkept = 0;
    for (std::size_t i = 0; i < keep; ++i) zkept += std::exp(x[idx[i]] / double(p.temperature) - mx);
    *kept_mass = zkept / z;
    return std::set<int>(idx.begin(), idx.begin() + keep);
}

struct GpuPick {
    std::vector<int> tok;
    std::vector<float> lp, kept;
};
GpuPick gpu_sample(const std::vector<float>& logits, int rows, int V, const model::SamplingParams& p,
                   const std::vector<double>& u) {
    DeviceBuffer dl = DeviceBuffer::from(logits), du = DeviceBuffer::from(u), ds(std::size_t(rows) * V * 4),
                 dt(rows * 4), dlp(rows * 4), dk(rows * 4);
    gpu::lm_sample(dl.as<float>(), rows, V, p.temperature, p.top_k, p.top_p, du.as<double>(), ds.as<float>(),
                   dt.as<int>(), dlp.as<float>(), dk.as<float>(), nullptr);
    GpuPick g{std::vector<int>(rows), std::vector<float>(rows), std::vector<float>(rows)};
    dt.download(g.tok.data(), rows * 4);
    dlp.download(g.lp.data(), rows * 4);
    dk.download(g.kept.data(), rows * 4);
    return g;
}
}  // namespace
#endif

TEST(Qwen3GpuKernels, SamplingKeepsTheCpuSetAndMass) {
    REQUIRE_GPU();
#if CADMATE_HAVE_CUDA
    for (const int V : {1000, 151936}) {
        const int R = 6;
        auto logits = randn(std::size_t(R) * V, 11, 3.0f);
        for (int i = 0; i < 40; ++i) logits[2 * V + i] = 9.0f;  // row 2: a 40-way tie at the top
        std::vector<double> u(R);
        for (int r = 0; r < R; ++r) u[r] = (r + 0.37) / R;
        for (const model::SamplingParams p : {model::SamplingParams{false, 0.95f, 0.9f, 0}, model::SamplingParams{false, 0.7f, 1.0f, 50},
                                              model::SamplingParams{false, 1.3f, 0.5f, 20}, model::SamplingParams{false, 1.0f, 1.0f, 0},
                                              model::SamplingParams{false, 0.95f, 0.9f, 7}}) {
            const GpuPick g = gpu_sample(logits, R, V, p, u);
            for (int r = 0; r < R; ++r) {
                const float* x = logits.data() + std::size_t(r) * V;
                double mass = 0;
                const std::set<int> keep = kept_set(x, V, p, &mass);
                EXPECT_TRUE(keep.count(g.tok[r])) << "V " << V << " row " << r << " k " << p.top_k << " p " << p.top_p;
                EXPECT_NEAR(g.kept[r], mass, 1e-5 * std::max(1.0, mass));
                const double mx = *std::max_element(x, x + V) / double(p.temperature);
                double z = 0;
                for (int i = 0; i < V; ++i) z += std::exp(x[i] / double(p.temperature) - mx);
                EXPECT_NEAR(g.lp[r], x[g.tok[r]] / double(p.temperature) - mx - std::log(z), 1e-4);
            }
        }
    }
#endif
}

TEST(Qwen3GpuKernels, SamplingDrawsTheKeptDistribution) {
    REQUIRE_GPU();
#if CADMATE_HAVE_CUDA
    // Stratified uniforms over N copies of one row: token counts are N times the kept
    // probabilities (to within one per token), ties cut by lower id.
    const int V = 9, N = 20000;
    const std::vector<float> row = {2.0f, 0.5f, 2.0f, -1.0f, 1.5f, 2.0f, 0.0f, 1.0f, -3.0f};
    std::vector<float> logits;
    for (int i = 0; i < N; ++i) logits.insert(logits.end(), row.begin(), row.end());
    std::vector<double> u(N);
    for (int i = 0; i < N; ++i) u[i] = (i + 0.5) / N;
    for (const model::SamplingParams p : {model::SamplingParams{false, 1.0f, 1.0f, 0}, model::SamplingParams{false, 0.8f, 1.0f, 2},
                                          model::SamplingParams{false, 1.0f, 0.6f, 0}}) {
        const GpuPick g = gpu_sample(logits, N, V, p, u);
        double mass = 0;
        const std::set<int> keep = kept_set(row.data(), V, p, &mass);
        double zkept = 0;
        for (int t : keep) zkept += std::exp(row[t] / double(p.temperature));
        std::vector<int> count(V, 0);
        for (int t : g.tok) ++count[t];
        for (int t = 0; t < V; ++t) {
            const double want = keep.count(t) ? N * std::exp(row[t] / double(p.temperature)) / zkept : 0.0;
            EXPECT_NEAR(count[t], want, 1.5) << "token " << t << " k " << p.top_k << " p " << p.top_p;
        }
    }
    // (The second setting, top-k 2 over the three-way tie of ids 0, 2, 5, keeps 0 and 2.)
#endif
}

TEST(Qwen3Gpu, Fp32MatchesTransformersGolden) {
    REQUIRE_GPU();
#if CADMATE_HAVE_CUDA
    for (const char* name : {"qwen3-tiny-tied", "qwen3-tiny-untied"}) {
        const std::string dir = model_test::source_path(std::string("tests/fixtures/") + name);
        ASSERT_TRUE(std::filesystem::exists(dir + "/golden.json")) << dir;
        gpu::Qwen3GpuOptions opt;
        opt.dtype = LmType::f32;
        opt.page_size = 4;  // several pages even for short prompts
        opt.kv_tokens = 4096;
        gpu::Qwen3Gpu lm(model::load_qwen3_weights(model::Checkpoint(dir)), opt);
        const int V = lm.config().vocab_size;
        const auto j = nlohmann::json::parse(model::read_text_file(dir + "/golden.json"));
        for (const auto& c : j["cases"]) {
            const auto prompt = c["prompt"].get<std::vector<int>>();
            const auto want = c["logits"].get<std::vector<std::vector<double>>>();
            const int s = lm.new_sequence();
            std::vector<model::LmStep> steps;
            std::vector<int> rows;
            for (std::size_t i = 0; i < prompt.size(); ++i) {
                steps.push_back({s, prompt[i]});
                rows.push_back(static_cast<int>(i));
            }
            const auto got = lm.forward(steps, rows);
            for (std::size_t t = 0; t < prompt.size(); ++t) {
                double m = 0;
                for (int v = 0; v < V; ++v) m = std::max(m, std::abs(got[t * V + v] - want[t][static_cast<std::size_t>(v)]));
                EXPECT_LT(m, 1e-4) << name << " position " << t;
            }
            lm.release(s);
            model::GenerateOptions g;
            g.max_new = static_cast<int>(c["greedy"].size());
            g.sampling.greedy = true;
            EXPECT_EQ(model::generate(lm, nullptr, prompt, 1, g)[0].ids, c["greedy"].get<std::vector<int>>()) << name;
        }
        EXPECT_EQ(lm.free_kv_pages(), 4096 / 4);  // every sequence released
    }
#endif
}

TEST(Qwen3Gpu, ForksOfAPagedPrefixDecodeLikeFreshSequences) {
    REQUIRE_GPU();
#if CADMATE_HAVE_CUDA
    const std::string dir = model_test::source_path("tests/fixtures/qwen3-tiny-untied");
    ASSERT_TRUE(std::filesystem::exists(dir + "/config.json")) << dir;
    const model::Qwen3Weights w = model::load_qwen3_weights(model::Checkpoint(dir));
    const model::Qwen3Cpu cpu(w);
    gpu::Qwen3GpuOptions opt;
    opt.dtype = LmType::f32;
    opt.page_size = 4;
    opt.kv_tokens = 64;  // 16 pages
    gpu::Qwen3Gpu lm(w, opt);
    const int V = lm.config().vocab_size;
    const std::vector<int> prompt = {5, 9, 2, 77, 31, 8};  // 1.5 pages: the fork copies a partial page
    const int base = lm.new_sequence();
    std::vector<model::LmStep> steps;
    for (int t : prompt) steps.push_back({base, t});
    lm.forward(steps, std::vector<int>{});
    const int f1 = lm.fork(base), f2 = lm.fork(base);
    // One batched decode step: three sequences, three different tokens.
    const std::vector<model::LmStep> step = {{base, 10}, {f1, 11}, {f2, 12}};
    const auto got = lm.forward(step, std::vector<int>{2, 0, 1});
    for (int i = 0; i < 3; ++i) {
        model::KVCache kc = cpu.new_cache();
        std::vector<int> full = prompt;
        full.push_back(10 + i);
        const auto want = cpu.prefill(kc, full);
        const int row = i == 0 ? 1 : i == 1 ? 2 : 0;  // out_rows order {2, 0, 1}
        std::vector<float> g(got.begin() + row * V, got.begin() + (row + 1) * V);
        EXPECT_LT(max_abs_diff(g, want), 1e-4) << "sample " << i;
    }
    // Exhaustion: an error naming the cache, and no sequence changes length.
    const int len_before = lm.length(base);
    std::vector<model::LmStep> big;
    for (int i = 0; i < 100; ++i) big.push_back({base, 3});
    EXPECT_THROW(lm.forward(big, std::vector<int>{}), model::ModelError);
    EXPECT_EQ(lm.length(base), len_before);
    lm.release(base), lm.release(f1), lm.release(f2);
    EXPECT_EQ(lm.free_kv_pages(), 16);
#endif
}

TEST(Qwen3Gpu, ForkedSamplesReadingTheirPromptOnceDecodeLikeFreshSequences) {
    REQUIRE_GPU();
#if CADMATE_HAVE_CUDA
    // The forward with shared-prefix attention (forced on for this small model: any block
    // count fills "the GPU"): an 11-token prompt forked into 12 samples, a 6-token one into 5,
    // and an unrelated sequence, three batched decode steps with different tokens a row;
    // every row's logits against the CPU prefilling its whole sequence from scratch.
    const std::string dir = model_test::source_path("tests/fixtures/qwen3-tiny-untied");
    ASSERT_TRUE(std::filesystem::exists(dir + "/config.json")) << dir;
    const model::Qwen3Weights w = model::load_qwen3_weights(model::Checkpoint(dir));
    const model::Qwen3Cpu cpu(w);
    gpu::Qwen3GpuOptions opt;
    opt.dtype = LmType::f32;
    opt.page_size = 4;
    opt.kv_tokens = 1024;
    opt.shared_prefix_min_blocks = 1;
    gpu::Qwen3Gpu lm(w, opt);
    const int V = lm.config().vocab_size;
    std::vector<int> seqs;
    std::vector<std::vector<int>> text;  // every row's tokens so far
    for (const auto& [prompt, k] : {std::pair{std::vector<int>{5, 9, 2, 77, 31, 8, 120, 3, 3, 64, 200}, 12},
                                    std::pair{std::vector<int>{1, 2, 3, 4, 5, 6}, 5}, std::pair{std::vector<int>{42, 43}, 1}}) {
        const int base = lm.new_sequence();
        std::vector<model::LmStep> steps;
        for (int t : prompt) steps.push_back({base, t});
        lm.forward(steps, std::vector<int>{});
        for (int j = 0; j < k; ++j) {
            seqs.push_back(j == 0 ? base : lm.fork(base));
            text.push_back(prompt);
        }
    }
    const int R = static_cast<int>(seqs.size());
    std::vector<int> rows(R);
    std::iota(rows.begin(), rows.end(), 0);
    const std::int64_t before = lm.shared_prefix_chunks();
    std::vector<float> got;
    for (int step = 0; step < 3; ++step) {
        std::vector<model::LmStep> st;
        for (int r = 0; r < R; ++r) {
            const int tok = (17 * r + 31 * step + 7) % V;
            st.push_back({seqs[r], tok});
            text[r].push_back(tok);
        }
        got = lm.forward(st, rows);
    }
    EXPECT_EQ(lm.shared_prefix_chunks() - before, 3);
    for (int r = 0; r < R; ++r) {
        model::KVCache kc = cpu.new_cache();
        const auto want = cpu.prefill(kc, text[r]);
        std::vector<float> g(got.begin() + r * V, got.begin() + (r + 1) * V);
        EXPECT_LT(max_abs_diff(g, want), 1e-4) << "row " << r;
    }
    // One more step with the plain attention (on forks of every row: the same history) gives
    // the same logits as with the shared prefix, to fp32 rounding.
    std::vector<model::LmStep> st;
    for (int r = 0; r < R; ++r) st.push_back({seqs[r], 9});
    lm.set_shared_prefix(false);
    std::vector<int> copies;
    for (int r = 0; r < R; ++r) copies.push_back(lm.fork(seqs[r]));
    std::vector<model::LmStep> st_copy;
    for (int r = 0; r < R; ++r) st_copy.push_back({copies[r], 9});
    const auto plain = lm.forward(st_copy, rows);
    lm.set_shared_prefix(true);
    const std::int64_t mid = lm.shared_prefix_chunks();
    const auto shared = lm.forward(st, rows);
    EXPECT_EQ(lm.shared_prefix_chunks() - mid, 1);
    EXPECT_LT(max_abs_diff(shared, plain), 1e-5);
#endif
}

TEST(Qwen3Gpu, SampledGenerationIsReproducibleAndScoredLikeTheCpu) {
    REQUIRE_GPU();
#if CADMATE_HAVE_CUDA
    const std::string dir = model_test::source_path("tests/fixtures/qwen3-tiny-untied");
    const model::Qwen3Weights w = model::load_qwen3_weights(model::Checkpoint(dir));
    const model::Qwen3Cpu cpu(w);
    gpu::Qwen3GpuOptions opt;
    opt.dtype = LmType::f32;
    opt.kv_tokens = 2048;
    gpu::Qwen3Gpu lm(w, opt);
    model::GenerateOptions g;
    g.max_new = 12;
    g.sampling = {false, 0.9f, 0.95f, 40};
    g.seed = 5;
    const std::vector<int> prompt = {4, 8, 15, 16, 23, 42};
    const auto a = model::generate(lm, nullptr, prompt, 4, g), b = model::generate(lm, nullptr, prompt, 4, g);
    const int V = lm.config().vocab_size;
    std::set<std::vector<int>> distinct;
    for (int k = 0; k < 4; ++k) {
        EXPECT_EQ(a[k].ids, b[k].ids) << "sample " << k;
        distinct.insert(a[k].ids);
        // The trainer's view: the CPU forward over prompt + sample, log_softmax at T.
        std::vector<int> full = prompt;
        full.insert(full.end(), a[k].ids.begin(), a[k].ids.end());
        model::KVCache kc = cpu.new_cache();
        const auto lg = cpu.prefill(kc, full, true);
        for (std::size_t t = 0; t < a[k].ids.size(); ++t) {
            const float* x = lg.data() + (prompt.size() - 1 + t) * V;
            const double mx = *std::max_element(x, x + V) / 0.9;
            double z = 0;
            for (int i = 0; i < V; ++i) z += std::exp(x[i] / 0.9 - mx);
            EXPECT_NEAR(a[k].logprobs[t], x[a[k].ids[t]] / 0.9 - mx - std::log(z), 1e-4) << "sample " << k << " token " << t;
        }
    }
    EXPECT_GT(distinct.size(), 1u);  // different streams, different samples
#endif
}

TEST(Qwen3Gpu, Bf16StaysNearFp32) {
    REQUIRE_GPU();
#if CADMATE_HAVE_CUDA
    const std::string dir = model_test::source_path("tests/fixtures/qwen3-tiny-tied");
    const model::Qwen3Weights w = model::load_qwen3_weights(model::Checkpoint(dir));
    gpu::Qwen3GpuOptions o32, o16;
    o32.dtype = LmType::f32;
    o16.dtype = LmType::bf16;
    o32.kv_tokens = o16.kv_tokens = 1024;
    gpu::Qwen3Gpu a(w, o32), b(w, o16);
    const std::vector<int> prompt = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12};
    std::vector<model::LmStep> sa, sb;
    const int qa = a.new_sequence(), qb = b.new_sequence();
    for (int t : prompt) sa.push_back({qa, t}), sb.push_back({qb, t});
    const auto la = a.forward(sa, std::vector<int>{11}), lb = b.forward(sb, std::vector<int>{11});
    double scale = 0;
    for (float x : la) scale = std::max(scale, double(std::abs(x)));
    // bf16 keeps 8 mantissa bits: relative error a few 1e-3 per operation.
    EXPECT_LT(max_abs_diff(la, lb), 0.05 * scale + 1e-3);
    EXPECT_GT(max_abs_diff(la, lb), 0.0);  // it did run in bf16
#endif
}

TEST(Qwen3Gpu, GraphsAndGemvGiveTheCublasLogits) {
    REQUIRE_GPU();
#if CADMATE_HAVE_CUDA
    // The decode path (lm_gemv, split attention past 16 positions, replayed graphs) against the
    // plain path (cuBLAS, one block per row and kv head, launches one by one) on the same
    // steps: a 70-token prompt, three forks, 64 batched decode steps of three rows (so the
    // graphs are captured, replayed, and re-captured when the attention split doubles).
    const std::string dir = model_test::source_path("tests/fixtures/qwen3-tiny-untied");
    const model::Qwen3Weights w = model::load_qwen3_weights(model::Checkpoint(dir));
    gpu::Qwen3GpuOptions plain, fast;
    plain.dtype = fast.dtype = LmType::f32;
    plain.kv_tokens = fast.kv_tokens = 2048;
    plain.gemv_max_rows = 0;
    plain.graphs = false;
    gpu::Qwen3Gpu a(w, plain), b(w, fast);
    const int V = a.config().vocab_size;
    std::vector<int> prompt(70);
    for (int i = 0; i < 70; ++i) prompt[i] = (i * 37 + 11) % V;
    std::vector<int> sa, sb;
    for (gpu::Qwen3Gpu* lm : {&a, &b}) {
        const int s = lm->new_sequence();
        std::vector<model::LmStep> steps;
        for (int t : prompt) steps.push_back({s, t});
        lm->forward(steps, std::vector<int>{});
        auto& seqs = lm == &a ? sa : sb;
        for (int k = 0; k < 3; ++k) seqs.push_back(lm->fork(s));
    }
    std::vector<int> tok = {1, 2, 3};
    for (int step = 0; step < 64; ++step) {
        std::vector<model::LmStep> xa, xb;
        for (int k = 0; k < 3; ++k) xa.push_back({sa[k], tok[k]}), xb.push_back({sb[k], tok[k]});
        const auto la = a.forward(xa, std::vector<int>{0, 1, 2}), lb = b.forward(xb, std::vector<int>{0, 1, 2});
        ASSERT_LT(max_abs_diff(la, lb), 1e-4) << "step " << step;
        for (int k = 0; k < 3; ++k)
            tok[k] = static_cast<int>(std::max_element(la.begin() + k * V, la.begin() + (k + 1) * V) - (la.begin() + k * V));
    }
    // Greedy picks on the device take the same path.
    std::vector<model::SampledToken> pa, pb;
    model::SamplingParams g;
    g.greedy = true;
    std::vector<model::LmStep> xa, xb;
    for (int k = 0; k < 3; ++k) xa.push_back({sa[k], tok[k]}), xb.push_back({sb[k], tok[k]});
    a.forward_pick(xa, std::vector<int>{0, 1, 2}, g, {}, &pa);
    b.forward_pick(xb, std::vector<int>{0, 1, 2}, g, {}, &pb);
    for (int k = 0; k < 3; ++k) {
        EXPECT_EQ(pa[k].token, pb[k].token);
        EXPECT_NEAR(pa[k].logprob, pb[k].logprob, 1e-4);
    }
#endif
}

TEST(Qwen3Gpu, Qwen3VlTextMatchesTransformersGolden) {
    REQUIRE_GPU();
#if CADMATE_HAVE_CUDA
    // Qwen3-VL's language side on the GPU: MRoPE positions, image rows fed with the golden
    // vision embeddings, DeepStack after the first layers; logits of every position against
    // transformers (1e-4) and the 8 greedy tokens (decode positions = length + rope_delta).
    // max_rows 7 cuts the prompts so image runs straddle chunks.
    const std::string dir = model_test::source_path("tests/fixtures/qwen3vl-tiny");
    ASSERT_TRUE(std::filesystem::exists(dir + "/golden.json")) << dir;
    const model::Qwen3VLConfig cfg = model::load_qwen3vl_config(dir + "/config.json");
    const model::Qwen3Weights w = model::load_qwen3vl_text_weights(dir, cfg);
    const auto j = nlohmann::json::parse(model::read_text_file(dir + "/golden.json"));
    const int V = cfg.text.vocab_size, H = cfg.text.hidden_size;
    for (const int max_rows : {2048, 7}) {
        gpu::Qwen3GpuOptions opt;
        opt.dtype = LmType::f32;
        opt.page_size = 4;
        opt.kv_tokens = 1024;
        opt.max_rows = max_rows;
        gpu::Qwen3Gpu lm(w, opt);
        for (const auto& c : j["cases"]) {
            const auto ids = c["input_ids"].get<std::vector<int>>();
            const auto pos = c["position_ids"].get<std::vector<std::vector<int>>>();
            const int delta = c["rope_delta"].get<int>();
            std::vector<float> embeds, ds_by_image[2];
            int layers = 0;
            for (int im : c["images"].get<std::vector<int>>()) {
                const auto& img = j["images"][static_cast<std::size_t>(im)];
                for (const auto& row : img["embeds"])
                    for (double x : row) embeds.push_back(static_cast<float>(x));
                layers = static_cast<int>(img["deepstack"].size());
                for (int l = 0; l < layers; ++l)
                    for (const auto& row : img["deepstack"][static_cast<std::size_t>(l)])
                        for (double x : row) ds_by_image[l].push_back(static_cast<float>(x));
            }
            std::vector<float> deepstack;  // [layers][rows][H]
            for (int l = 0; l < layers; ++l) deepstack.insert(deepstack.end(), ds_by_image[l].begin(), ds_by_image[l].end());
            const int s = lm.new_sequence();
            std::vector<model::LmStep> steps;
            std::vector<std::array<int, 3>> p3;
            std::vector<int> rows, emb_steps;
            for (std::size_t i = 0; i < ids.size(); ++i) {
                steps.push_back({s, ids[i]});
                p3.push_back({pos[0][i], pos[1][i], pos[2][i]});
                rows.push_back(static_cast<int>(i));
                if (ids[i] == cfg.image_token_id) emb_steps.push_back(static_cast<int>(i));
            }
            ASSERT_EQ(emb_steps.size() * static_cast<std::size_t>(H), embeds.size());
            gpu::Qwen3Gpu::RowInputs in;
            in.pos = p3;
            in.embed_steps = emb_steps;
            in.embeds = embeds.data();
            in.deepstack_layers = emb_steps.empty() ? 0 : layers;
            in.deepstack = deepstack.data();
            const auto got = lm.forward_rows(steps, rows, in);
            const auto want = c["logits"].get<std::vector<std::vector<double>>>();
            for (std::size_t t = 0; t < ids.size(); ++t) {
                double m = 0;
                for (int v = 0; v < V; ++v) m = std::max(m, std::abs(got[t * V + v] - want[t][static_cast<std::size_t>(v)]));
                EXPECT_LT(m, 1e-4) << "position " << t << " max_rows " << max_rows;
            }
            // Greedy: argmax of the last prompt row, then text steps at length + rope_delta.
            std::vector<int> greedy;
            const float* last = got.data() + (ids.size() - 1) * V;
            int tok = static_cast<int>(std::max_element(last, last + V) - last);
            for (int k = 0; k < 8; ++k) {
                greedy.push_back(tok);
                const int p = lm.length(s) + delta;
                const std::vector<std::array<int, 3>> pp = {{p, p, p}};
                gpu::Qwen3Gpu::RowInputs step_in;
                step_in.pos = pp;
                const std::vector<model::LmStep> st = {{s, tok}};
                const auto lg = lm.forward_rows(st, std::vector<int>{0}, step_in);
                tok = static_cast<int>(std::max_element(lg.begin(), lg.end()) - lg.begin());
            }
            EXPECT_EQ(greedy, c["greedy"].get<std::vector<int>>()) << "max_rows " << max_rows;
            lm.release(s);
        }
    }
#endif
}

TEST(Qwen3Gpu, Qwen3VlCausalLmOnTheGpuGeneratesTheGoldenTokens) {
    REQUIRE_GPU();
#if CADMATE_HAVE_CUDA
    // The device-agnostic Qwen3-VL CausalLm (the same row plan as the CPU) on the CUDA
    // decoder: golden images queued, greedy generation with picks on the device equals
    // transformers' tokens; two forks of one prompt decode alike.
    const std::string dir = vl_test::fixture_dir();
    ASSERT_TRUE(std::filesystem::exists(dir + "/golden.json")) << dir;
    const model::Qwen3VLConfig cfg = model::load_qwen3vl_config(dir + "/config.json");
    const model::Qwen3Weights w = model::load_qwen3vl_text_weights(dir, cfg);
    const auto g = nlohmann::json::parse(model::read_text_file(dir + "/golden.json"));
    const auto all = vl_test::golden_images(g);
    gpu::Qwen3GpuOptions opt;
    opt.dtype = LmType::f32;
    opt.page_size = 4;
    opt.kv_tokens = 1024;
    gpu::Qwen3Gpu text(w, opt);
    gpu::Qwen3GpuVlBackend backend(text);
    model::Qwen3VLLm lm(cfg, backend);
    EXPECT_STREQ(lm.device(), "cuda");
    for (const auto& cs : g["cases"]) {
        const auto ids = cs["input_ids"].get<std::vector<int>>();
        std::vector<model::ImageFeatures> images;
        for (const int i : cs["images"].get<std::vector<int>>()) images.push_back(all.at(static_cast<std::size_t>(i)));
        lm.queue_images(images);
        model::GenerateOptions o;
        o.max_new = static_cast<int>(cs["greedy"].size());
        o.sampling.greedy = true;
        const auto gen = model::generate(lm, nullptr, ids, 2, o);
        EXPECT_EQ(gen[0].ids, cs["greedy"].get<std::vector<int>>());
        EXPECT_EQ(gen[1].ids, gen[0].ids);
        EXPECT_EQ(lm.queued_images(), 0u);
    }
    EXPECT_EQ(text.free_kv_pages(), 1024 / 4);  // every sequence released
#endif
}
