#include "model/vision/bicubic_resize.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "model/common/model_error.hpp"

namespace cadmate::model {

namespace {

// Keys' cubic convolution with a = -0.5, in each library's own operation order so the
// double weights (and so their rounding to fixed point) come out the same.
double cubic_torch(double x) {
    constexpr double a = -0.5;
    x = std::abs(x);
    if (x < 1.0) return ((a + 2) * x - (a + 3)) * x * x + 1;
    if (x < 2.0) return ((a * x - 5 * a) * x + 8 * a) * x - 4 * a;
    return 0.0;
}

double cubic_pillow(double x) {
    constexpr double a = -0.5;
    if (x < 0.0) x = -x;
    if (x < 1.0) return ((a + 2.0) * x - (a + 3.0)) * x * x + 1;
    if (x < 2.0) return (((x - 5) * x + 8) * x - 4) * a;
    return 0.0;
}

// One axis: for each output index the first input index, the tap count and the
// fixed-point weights (ksize per output, zero padded).
struct AxisTaps {
    int ksize = 0;
    int precision = 0;
    std::vector<int> first, count;
    std::vector<int> weight;
};

AxisTaps axis_taps(int in, int out, BicubicFlavor flavor) {
    AxisTaps t;
    const double scale = static_cast<double>(in) / out;
    const double filterscale = std::max(scale, 1.0);  // widen the filter when shrinking
    const double support = 2.0 * filterscale;
    t.ksize = static_cast<int>(std::ceil(support)) * 2 + 1;
    std::vector<double> w(static_cast<std::size_t>(out) * t.ksize, 0.0);
    t.first.resize(static_cast<std::size_t>(out));
    t.count.resize(static_cast<std::size_t>(out));
    double max_w = 0;
    for (int o = 0; o < out; ++o) {
        const double center = (o + 0.5) * scale;
        const double inv = 1.0 / filterscale;
        const int lo = std::max(static_cast<int>(center - support + 0.5), 0);
        const int n = std::clamp(std::min(static_cast<int>(center + support + 0.5), in) - lo, 0, t.ksize);
        double* k = &w[static_cast<std::size_t>(o) * t.ksize];
        double total = 0;
        for (int j = 0; j < n; ++j) {
            const double x = (j + lo - center + 0.5) * inv;
            k[j] = flavor == BicubicFlavor::Torchvision ? cubic_torch(x) : cubic_pillow(x);
            total += k[j];
        }
        if (total != 0.0)
            for (int j = 0; j < n; ++j) {
                k[j] /= total;
                max_w = std::max(max_w, k[j]);
            }
        t.first[static_cast<std::size_t>(o)] = lo;
        t.count[static_cast<std::size_t>(o)] = n;
    }
    if (flavor == BicubicFlavor::Pillow) {
        t.precision = 32 - 8 - 2;  // Pillow's PRECISION_BITS for 8-bit images
    } else {
        // torch's compute_index_ranges_int16_weights: the most fraction bits for which the
        // largest weight still fits an int16.
        for (t.precision = 0; t.precision < 22; ++t.precision)
            if (static_cast<int>(0.5 + max_w * (1 << (t.precision + 1))) >= (1 << 15)) break;
    }
    t.weight.resize(w.size());
    for (std::size_t i = 0; i < w.size(); ++i) {
        const double v = w[i] * (1 << t.precision);
        t.weight[i] = v < 0 ? static_cast<int>(-0.5 + v) : static_cast<int>(0.5 + v);
    }
    return t;
}

std::uint8_t clip8(long long acc, int precision) {
    return static_cast<std::uint8_t>(std::clamp<long long>(acc >> precision, 0, 255));
}

}  // namespace

std::vector<std::uint8_t> resize_bicubic_rgb8(std::span<const std::uint8_t> rgb, int width, int height,
                                              int out_width, int out_height, BicubicFlavor flavor) {
    if (width <= 0 || height <= 0 || out_width <= 0 || out_height <= 0)
        throw ModelError("resize_bicubic_rgb8: sizes must be positive (" + std::to_string(width) + "x" +
                         std::to_string(height) + " -> " + std::to_string(out_width) + "x" +
                         std::to_string(out_height) + ")");
    if (rgb.size() != static_cast<std::size_t>(width) * height * 3)
        throw ModelError("resize_bicubic_rgb8: " + std::to_string(rgb.size()) + " bytes for a " +
                         std::to_string(width) + "x" + std::to_string(height) + " RGB image");
    std::vector<std::uint8_t> cur(rgb.begin(), rgb.end());
    int w = width;
    // Both libraries: the horizontal pass first (when the width changes), then the vertical.
    if (out_width != width) {
        const AxisTaps t = axis_taps(width, out_width, flavor);
        std::vector<std::uint8_t> next(static_cast<std::size_t>(out_width) * height * 3);
        for (int y = 0; y < height; ++y)
            for (int o = 0; o < out_width; ++o) {
                const int* k = &t.weight[static_cast<std::size_t>(o) * t.ksize];
                const std::uint8_t* src = &cur[(static_cast<std::size_t>(y) * w + t.first[o]) * 3];
                for (int c = 0; c < 3; ++c) {
                    long long acc = 1ll << (t.precision - 1);
                    for (int j = 0; j < t.count[o]; ++j) acc += static_cast<long long>(src[j * 3 + c]) * k[j];
                    next[(static_cast<std::size_t>(y) * out_width + o) * 3 + c] = clip8(acc, t.precision);
                }
            }
        cur.swap(next);
        w = out_width;
    }
    if (out_height != height) {
        const AxisTaps t = axis_taps(height, out_height, flavor);
        std::vector<std::uint8_t> next(static_cast<std::size_t>(w) * out_height * 3);
        for (int o = 0; o < out_height; ++o) {
            const int* k = &t.weight[static_cast<std::size_t>(o) * t.ksize];
            for (int x = 0; x < w * 3; ++x) {
                long long acc = 1ll << (t.precision - 1);
                for (int j = 0; j < t.count[o]; ++j)
                    acc += static_cast<long long>(cur[static_cast<std::size_t>(t.first[o] + j) * w * 3 + x]) * k[j];
                next[static_cast<std::size_t>(o) * w * 3 + x] = clip8(acc, t.precision);
            }
        }
        cur.swap(next);
    }
    return cur;
}

}  // namespace cadmate::model
