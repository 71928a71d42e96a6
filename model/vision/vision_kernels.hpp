// The CPU pieces the Qwen3-VL vision encoder needs beyond model/qwen3/kernels.hpp (whose
// linear() does the GEMMs): LayerNorm, the two GELUs, and full (non-causal) attention
// within packed segments, all fp32 and threaded with TBB.
#pragma once

#include <cstddef>
#include <vector>

namespace cadmate::model::cpu {

// y[r] = (x[r] - mean) / sqrt(var + eps) * weight + bias over rows of n (biased variance,
// statistics in double). x and y may alias.
void layer_norm(const float* x, float* y, int rows, int n, const float* weight, const float* bias, double eps);
// gelu_pytorch_tanh: 0.5 x (1 + tanh(sqrt(2/pi) (x + 0.044715 x^3))).
void gelu_tanh(float* x, std::size_t n);
// nn.GELU(): 0.5 x (1 + erf(x / sqrt 2)).
void gelu_erf(float* x, std::size_t n);

// qkv: [rows][3 * heads * head_dim] as the fused projection lays it out (q | k | v, head
// h at h * head_dim inside each). out: [rows][heads * head_dim]. Each segment (start,
// length) attends only to itself; softmax(q k^T * scale) v per head.
struct Segment {
    int start = 0, length = 0;
};
void segment_attention(const float* qkv, float* out, int heads, int head_dim, const std::vector<Segment>& segments,
                       float scale);

}  // namespace cadmate::model::cpu
