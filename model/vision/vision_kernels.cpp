#include "model/vision/vision_kernels.hpp"

#include <Eigen/Core>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

namespace cadmate::model::cpu {

namespace {
using RowMat = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using Strided = Eigen::Map<const RowMat, 0, Eigen::OuterStride<>>;
using StridedOut = Eigen::Map<RowMat, 0, Eigen::OuterStride<>>;
constexpr int kQueryBlock = 64;  // queries per task: one score block stays in cache
}  // namespace

void layer_norm(const float* x, float* y, int rows, int n, const float* weight, const float* bias, double eps) {
    tbb::parallel_for(0, rows, [&](int r) {
        const float* v = x + static_cast<std::size_t>(r) * n;
        float* o = y + static_cast<std::size_t>(r) * n;
        double mean = 0;
        for (int i = 0; i < n; ++i) mean += v[i];
        mean /= n;
        double var = 0;
        for (int i = 0; i < n; ++i) var += (v[i] - mean) * (v[i] - mean);
        var /= n;
        const float m = static_cast<float>(mean);
        const float rstd = static_cast<float>(1.0 / std::sqrt(var + eps));
        for (int i = 0; i < n; ++i) o[i] = (v[i] - m) * rstd * weight[i] + bias[i];
    });
}

void gelu_tanh(float* x, std::size_t n) {
    const float beta = static_cast<float>(std::sqrt(2.0 / M_PI)), kappa = 0.044715f;
    for (std::size_t i = 0; i < n; ++i) {
        const float v = x[i];
        x[i] = 0.5f * v * (1.0f + std::tanh(beta * (v + kappa * v * v * v)));
    }
}

void gelu_erf(float* x, std::size_t n) {
    const float inv_sqrt2 = static_cast<float>(M_SQRT1_2);
    for (std::size_t i = 0; i < n; ++i) x[i] = 0.5f * x[i] * (1.0f + std::erf(x[i] * inv_sqrt2));
}

void segment_attention(const float* qkv, float* out, int heads, int head_dim, const std::vector<Segment>& segments,
                       float scale) {
    const int hidden = heads * head_dim, stride = 3 * hidden;
    struct Task {
        int seg, head, q0;
    };
    std::vector<Task> tasks;
    for (int s = 0; s < static_cast<int>(segments.size()); ++s)
        for (int h = 0; h < heads; ++h)
            for (int q0 = 0; q0 < segments[static_cast<std::size_t>(s)].length; q0 += kQueryBlock)
                tasks.push_back({s, h, q0});
    tbb::parallel_for(std::size_t{0}, tasks.size(), [&](std::size_t ti) {
        const Task& t = tasks[ti];
        const Segment& sg = segments[static_cast<std::size_t>(t.seg)];
        const int nq = std::min(kQueryBlock, sg.length - t.q0);
        const float* base = qkv + static_cast<std::size_t>(sg.start) * stride + static_cast<std::size_t>(t.head) * head_dim;
        const Strided q(base + static_cast<std::size_t>(t.q0) * stride, nq, head_dim, Eigen::OuterStride<>(stride));
        const Strided k(base + hidden, sg.length, head_dim, Eigen::OuterStride<>(stride));
        const Strided v(base + 2 * hidden, sg.length, head_dim, Eigen::OuterStride<>(stride));
        RowMat p = (q * k.transpose()) * scale;
        for (int i = 0; i < nq; ++i) {
            const float mx = p.row(i).maxCoeff();
            p.row(i) = (p.row(i).array() - mx).exp();
            p.row(i) /= p.row(i).sum();
        }
        StridedOut o(out + (static_cast<std::size_t>(sg.start) + t.q0) * hidden + static_cast<std::size_t>(t.head) * head_dim,
                     nq, head_dim, Eigen::OuterStride<>(hidden));
        o.noalias() = p * v;
    });
}

}  // namespace cadmate::model::cpu
