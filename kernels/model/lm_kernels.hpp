// Host-callable launchers of the Qwen3 forward's CUDA kernels (no CUDA headers here, so
// plain C++ can call them). Activations that feed a GEMM and the KV cache are stored in the
// model's precision `LmType` (fp32 or bf16); the residual stream, norms, RoPE, softmax and
// every reduction are fp32, as transformers computes them. Pointers are device pointers;
// `stream` is a cudaStream_t. The CPU twins are model/qwen3/kernels.hpp and the CPU
// forward's attention (tests/test_qwen3_gpu.cpp compares them on random inputs).
#pragma once

#include <cstddef>
#include <cstdint>

namespace cadmate::gpu {

enum class LmType { f32, bf16 };
inline std::size_t lm_type_bytes(LmType t) { return t == LmType::f32 ? 4 : 2; }

// h[r, :] = float(embed[tokens[r], :]); embed [vocab, H] of type t.
void lm_embed(const void* embed, LmType t, const int* tokens, int rows, int H, float* h, void* stream);

// y[r, :] = T(w * x[src_r, :] / sqrt(mean(x[src_r]^2) + eps)), src_r = rows_idx ? rows_idx[r] : r.
void lm_rms_norm(const float* x, const int* rows_idx, int rows, int H, const float* w, float eps, void* y, LmType t,
                 void* stream);

// Per row r of qkv [rows, (NH + 2 NKV) D] fp32 (+ bias [(NH + 2 NKV) D] if not null): q heads
// and k heads RMS-normed over D with qn / kn, then NeoX RoPE (rotate_half, fp32) with angle
// p * inv_freq[j] for frequency j < D/2, p = pos[r * pos_stride + (axis ? axis[j] : 0)]:
// plain RoPE is pos_stride 1 and no axis; Qwen3-VL's MRoPE is pos [rows][3] (t, h, w) and
// axis [D/2] in {0, 1, 2} (model/qwen3/kernels.hpp mrope_axis). q written to q [rows, NH D]
// fp32, k and v to the cache slot slot[r]: cache [slots][NKV D] of type t (this layer's slice).
void lm_qk_norm_rope(const float* qkv, const float* bias, int rows, int NH, int NKV, int D, const float* qn,
                     const float* kn, float eps, const int* pos, int pos_stride, const int* axis, const float* inv_freq,
                     const int* slot, void* k_cache, void* v_cache, LmType t, float* q, void* stream);

// h[rows_idx[i], :] = src[i, :] (add: +=) for i < n; src [n, H] fp32. Qwen3-VL: image rows
// take the vision embeddings instead of a token's; DeepStack adds features after a layer.
void lm_set_rows(float* h, const int* rows_idx, const float* src, int n, int H, bool add, void* stream);

// How lm_attention spreads a row's positions over blocks: splits = 1 is one block per
// (row, kv head); splits > 1 cuts positions into chunks of split_len (blocks past a row's
// length do nothing) with partial results in work (lm_attention_work_floats floats).
constexpr int kLmAttentionSplitChunk = 16;
struct LmAttentionSplit {
    int splits = 1;
    int split_len = 0;
    float* work = nullptr;
};
// The split for a step of `rows` rows whose longest row has max_len positions on a GPU of
// sm_count SMs: one split when rows x NKV blocks already fill the GPU, else chunks of
// kLmAttentionSplitChunk positions, their count rounded up to a power of two (so one
// captured graph serves a range of lengths); when `work` (work_floats floats) holds fewer
// splits, the chunks double.
LmAttentionSplit lm_attention_split(int rows, int NKV, int max_len, int sm_count, float* work, std::size_t work_floats,
                                    int NH, int D);
std::size_t lm_attention_work_floats(int rows, int NH, int D, int splits);

// Causal GQA attention over a paged cache: row r attends to positions [0, len[r]) of its
// sequence, whose token slots are pages[page_off[r] + p / page_size] * page_size + p % page_size.
// out [rows, NH D] of type t. Softmax in fp32 with scale 1/sqrt(D). The result does not
// depend on the split beyond fp32 rounding of the merge.
void lm_attention(const float* q, const void* k_cache, const void* v_cache, LmType t, const int* pages,
                  const int* page_off, const int* len, int page_size, int rows, int NH, int NKV, int D, void* out,
                  void* stream, const LmAttentionSplit& split = {});

// The same attention for rows grouped by a shared-prefix plan (model/qwen3/
// shared_prefix_plan.hpp): block b of `blocks` holds the rows block_rows[b * RB ..] (RB =
// lm_shared_attention_rows_per_block; -1 pads) whose positions [0, block_prefix[b]) have
// the same page ids; that prefix is read once for all of them. Same result as lm_attention
// to fp32 rounding. Shapes: lm_shared_attention_supports (else use lm_attention).
int lm_shared_attention_rows_per_block(int NH, int NKV);  // 32 / (NH / NKV); 0: unsupported
bool lm_shared_attention_supports(int NH, int NKV, int D);
// bf16 caches with head_dim 128 take the tensor-core kernel (lm_attention_shared_mma.cu)
// unless this is set false (tests and benchmarks compare the two).
bool& lm_shared_attention_tensor_cores();
void lm_attention_shared(const float* q, const void* k_cache, const void* v_cache, LmType t, const int* pages,
                         const int* page_off, const int* len, int page_size, int NH, int NKV, int D,
                         const int* block_rows, const int* block_prefix, int blocks, void* out, void* stream);

// Skinny GEMM for decode steps of 1..8 rows, where the product is a stream of the weights:
// Y[r, o] = sum_i X[r, i] W[o, i] + beta Y[r, o] for W [out, in] and X [rows, in] of type t,
// Y [rows, out] fp32, fp32 accumulation (the CPU twin is model/qwen3/kernels.hpp linear()).
void lm_gemv(const void* W, const void* X, LmType t, int rows, int out, int in, float beta, float* Y, void* stream);
constexpr int kLmGemvMaxRows = 8;
// act[r, i] = T(silu(g) u), g = X[r] . W[i], u = X[r] . W[I + i], for the gate|up weights W
// [2I, in]: lm_gemv into [rows, 2I] then lm_swiglu, in one kernel (the same values bit for bit).
void lm_gemv_swiglu(const void* W, const void* X, LmType t, int rows, int I, int in, void* act, void* stream);

// out[r, i] = T(silu(gu[r, i]) * gu[r, I + i]) for gate|up rows gu [rows, 2I] fp32.
void lm_swiglu(const float* gu, int rows, int I, void* out, LmType t, void* stream);

// h[r, i] += b[i].
void lm_add_bias(float* h, const float* b, int rows, int H, void* stream);

// Greedy pick per row of logits [rows, V]: token = argmax (lowest index on ties),
// logprob = log_softmax(logits)[token].
void lm_argmax(const float* logits, int rows, int V, int* token, float* logprob, void* stream);

// Sampling per row of logits [rows, V] at temperature T with top-k (0: off) and top-p (1:
// off), the CPU sampler's kept set (lm_sample.cu): token, log_softmax(x / T)[token] and the
// kept probability mass. uniform [rows] in [0, 1) (the samples' own streams); scratch holds
// rows * V floats.
void lm_sample(const float* logits, int rows, int V, float temperature, int top_k, float top_p, const double* uniform,
               float* scratch, int* token, float* logprob, float* kept_mass, void* stream);

// Fills n values of type t with uniform(-scale, scale) from a hash of (seed, index): random
// weights for speed measurements (speed does not depend on the values).
void lm_fill_random(void* dst, LmType t, std::size_t n, float scale, std::uint64_t seed, void* stream);
void lm_fill_const(float* dst, std::size_t n, float value, void* stream);
// fp32 host values -> device values of type t (round to nearest even for bf16).
void lm_convert_from_f32(const float* src_device, void* dst, LmType t, std::size_t n, void* stream);

}  // namespace cadmate::gpu
