// Host-callable launchers of the Qwen3-VL vision encoder's CUDA kernels (no CUDA headers
// here, so plain C++ can call them). Activations that feed a GEMM or the attention are
// stored in the encoder's precision `LmType` (fp32 or bf16); the residual stream, GEMM
// outputs, LayerNorm statistics, rotary and softmax are fp32, as in the CPU encoder. Pointers
// are device pointers; `stream` is a cudaStream_t (nullptr: the legacy default stream). The
// CPU twins are model/vision/vision_kernels.hpp, vision_positions.hpp and the CPU encoder's
// own loops (tests/test_vision_gpu.cpp compares them on random inputs).
#pragma once

#include <cstddef>
#include <vector>

#include "kernels/model/lm_kernels.hpp"
#include "model/vision/vision_kernels.hpp"

namespace cadmate::gpu {

// y[r, :] = T((x[r] - mean) / sqrt(var + eps) * w + b) over `rows` rows of n fp32 values
// (biased variance, fp32 statistics in two passes; cpu::layer_norm uses double).
void vision_layer_norm(const float* x, int rows, int n, const float* w, const float* b, float eps, void* y, LmType t,
                       void* stream);

// out[r, i] = T(gelu(y[r, i] + b[i])) for y [rows, n] fp32 (a GEMM's output) and b [n]:
// tanh = gelu_pytorch_tanh (the ViT MLP), erf = nn.GELU() (the mergers).
enum class VisionGelu { tanh, erf };
void vision_bias_gelu(const float* y, const float* b, int rows, int n, VisionGelu kind, void* out, LmType t,
                      void* stream);

// x[r, i] += y[r, i] + b[i] for x, y [rows, n] fp32: a projection's bias and the residual add.
void vision_bias_residual(float* x, const float* y, const float* b, int rows, int n, void* stream);

// The patch embedding's bias and the interpolated learned position, for x [rows, H] fp32:
// x[r, j] = (x[r, j] + b[j]) + sum_k table[tap_row[4 r + k], j] * tap_w[4 r + k], k = 0..3 in
// order (vision_pos_taps' corners); table [positions, H] fp32.
void vision_add_bias_pos(float* x, const float* b, const float* table, const int* tap_row, const float* tap_w, int rows,
                         int H, void* stream);

// The 2-D rotary's cos/sin per (position p, frequency f): cos(float(p) * inv_freq[f]) in
// fp32 exactly as vision_rope computes it, [positions][inv_freq.size()] row-major.
struct VisionRopeTables {
    int positions = 0, quarter = 0;
    std::vector<float> cos, sin;
};
VisionRopeTables vision_rope_tables(int positions, const std::vector<float>& inv_freq);

// Per row r of qkv [rows, 3 NH D] fp32 (the fused projection's output without its bias):
// bias [3 NH D] added, then the 2 NH q and k heads rotated as vision_rope does at (row, col)
// = coords[2 r], coords[2 r + 1] (element i < D/2 pairs with i + D/2; frequency i mod D/4,
// the row for i mod D/2 < D/4 and the column after), v only biased. Tables [positions][D/4]
// from vision_rope_tables. Written to out [rows, 3 NH D] of type t.
void vision_bias_rope(const float* qkv, const float* bias, int rows, int NH, int D, const int* coords,
                      const float* cos_tab, const float* sin_tab, void* out, LmType t, void* stream);

// Full (non-causal) attention within segments, the twin of cpu::segment_attention: qkv
// [rows, 3 NH D] of type t (q | k | v, head h at h D), out [rows, NH D] of type t, softmax(q
// k^T * scale) v per head with an online softmax in fp32. The work is cut into tiles of query
// rows (vision_attention_tiles: one block per (tile, head)); `tiles` is that table on the
// device. D must be a multiple of 4 in [4, 256]: std::runtime_error otherwise.
std::vector<int> vision_attention_tiles(const std::vector<model::cpu::Segment>& segments, int D);  // [tiles][3]
void vision_segment_attention(const void* qkv, LmType t, int NH, int D, const int* tiles, int n_tiles, float scale,
                              void* out, void* stream);
int vision_attention_rows_per_tile(int D);

}  // namespace cadmate::gpu
