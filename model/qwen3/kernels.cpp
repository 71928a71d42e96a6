#include "model/qwen3/kernels.hpp"

#include <Eigen/Core>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

namespace cadmate::model::cpu {

namespace {
using RowMat = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
}

void linear(const float* x, int rows, int in, const float* w, int out, const float* bias, float* y) {
    const Eigen::Map<const RowMat> X(x, rows, in);
    const Eigen::Map<const RowMat> W(w, out, in);
    Eigen::Map<RowMat> Y(y, rows, out);
    // Blocks of output features: each task reads its own slice of the weight once.
    const int grain = std::max(16, out / 256);
    tbb::parallel_for(tbb::blocked_range<int>(0, out, grain), [&](const tbb::blocked_range<int>& r) {
        const int n = r.end() - r.begin();
        Y.middleCols(r.begin(), n).noalias() = X * W.middleRows(r.begin(), n).transpose();
        if (bias)
            for (int i = 0; i < rows; ++i)
                for (int o = r.begin(); o < r.end(); ++o) Y(i, o) += bias[o];
    });
}

void rms_norm(float* x, int rows, int n, int stride, const float* weight, double eps) {
    for (int r = 0; r < rows; ++r) {
        float* v = x + static_cast<std::size_t>(r) * static_cast<std::size_t>(stride);
        double ss = 0;
        for (int i = 0; i < n; ++i) ss += static_cast<double>(v[i]) * v[i];
        const float inv = 1.0f / std::sqrt(static_cast<float>(ss / n) + static_cast<float>(eps));
        for (int i = 0; i < n; ++i) v[i] = weight[i] * (v[i] * inv);
    }
}

void rms_norm_to(const float* x, float* y, int rows, int n, const float* weight, double eps) {
    std::copy(x, x + static_cast<std::size_t>(rows) * static_cast<std::size_t>(n), y);
    tbb::parallel_for(0, rows, [&](int r) { rms_norm(y + static_cast<std::size_t>(r) * n, 1, n, n, weight, eps); });
}

std::vector<float> rope_inv_freq(int head_dim, double theta) {
    std::vector<float> f(static_cast<std::size_t>(head_dim / 2));
    const float base = static_cast<float>(theta);
    for (int i = 0; i < head_dim / 2; ++i)
        f[static_cast<std::size_t>(i)] =
            1.0f / std::pow(base, static_cast<float>(2 * i) / static_cast<float>(head_dim));
    return f;
}

namespace {
// rotate_half with frequency i at position pos_of(i): one body for RoPE and MRoPE, so the
// two agree bit for bit when the positions do.
template <class PosOf>
void rotate(float* heads, int n_heads, int head_dim, PosOf pos_of, const std::vector<float>& inv_freq) {
    const int half = head_dim / 2;
    for (int i = 0; i < half; ++i) {
        const float a = static_cast<float>(pos_of(i)) * inv_freq[static_cast<std::size_t>(i)];
        const float c = std::cos(a), s = std::sin(a);
        for (int h = 0; h < n_heads; ++h) {
            float* x = heads + static_cast<std::size_t>(h) * head_dim;
            const float x1 = x[i], x2 = x[i + half];
            x[i] = x1 * c - x2 * s;
            x[i + half] = x2 * c + x1 * s;
        }
    }
}
}  // namespace

void rope(float* heads, int n_heads, int head_dim, int pos, const std::vector<float>& inv_freq) {
    rotate(heads, n_heads, head_dim, [pos](int) { return pos; }, inv_freq);
}

int mrope_axis(int i, const std::array<int, 3>& section) {
    if (i % 3 == 1 && i < 3 * section[1]) return 1;
    if (i % 3 == 2 && i < 3 * section[2]) return 2;
    return 0;
}

void mrope(float* heads, int n_heads, int head_dim, const std::array<int, 3>& pos, const std::vector<float>& inv_freq,
           const std::array<int, 3>& section) {
    rotate(heads, n_heads, head_dim, [&](int i) { return pos[static_cast<std::size_t>(mrope_axis(i, section))]; },
           inv_freq);
}

void swiglu(float* a, const float* b, std::size_t n) {
    for (std::size_t i = 0; i < n; ++i) a[i] = a[i] / (1.0f + std::exp(-a[i])) * b[i];
}

}  // namespace cadmate::model::cpu
