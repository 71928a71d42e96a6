#include "model/vision/image_preprocess.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "model/common/model_error.hpp"

namespace cadmate::model {

namespace {

std::string size_str(int h, int w) { return std::to_string(h) + "x" + std::to_string(w) + " (h x w)"; }

}  // namespace

std::array<int, 2> smart_resize(int height, int width, int factor, long long min_pixels, long long max_pixels) {
    if (height <= 0 || width <= 0 || factor <= 0)
        throw ModelError("smart_resize: image " + size_str(height, width) + " and factor " + std::to_string(factor) +
                         " must be positive");
    const double hd = height, wd = width, f = factor;
    if (std::max(hd, wd) / std::min(hd, wd) > 200)
        throw ModelError("smart_resize: image " + size_str(height, width) +
                         ": absolute aspect ratio must be smaller than 200");
    // Python's round() is half-to-even, which nearbyint gives in the default rounding mode.
    long long h_bar = static_cast<long long>(std::nearbyint(hd / f)) * factor;
    long long w_bar = static_cast<long long>(std::nearbyint(wd / f)) * factor;
    const double area = static_cast<double>(static_cast<long long>(height) * width);
    if (h_bar * w_bar > max_pixels) {
        const double beta = std::sqrt(area / static_cast<double>(max_pixels));
        h_bar = std::max<long long>(factor, static_cast<long long>(std::floor(hd / beta / f)) * factor);
        w_bar = std::max<long long>(factor, static_cast<long long>(std::floor(wd / beta / f)) * factor);
    } else if (h_bar * w_bar < min_pixels) {
        const double beta = std::sqrt(static_cast<double>(min_pixels) / area);
        h_bar = static_cast<long long>(std::ceil(hd * beta / f)) * factor;
        w_bar = static_cast<long long>(std::ceil(wd * beta / f)) * factor;
    }
    if (h_bar < factor || w_bar < factor || h_bar > (1 << 20) || w_bar > (1 << 20))
        throw ModelError("smart_resize: image " + size_str(height, width) + " gives an unusable size " +
                         size_str(static_cast<int>(h_bar), static_cast<int>(w_bar)));
    return {static_cast<int>(h_bar), static_cast<int>(w_bar)};
}

float normalize_pixel(std::uint8_t x, int c, const ImageProcessorConfig& cfg, BicubicFlavor flavor) {
    const auto ch = static_cast<std::size_t>(c);
    const float v = static_cast<float>(x);
    if (flavor == BicubicFlavor::Torchvision) {
        // TorchvisionBackend fuses rescale into normalize: mean and std (fp32) times 1/r.
        if (cfg.do_normalize) {
            const float inv_r = cfg.do_rescale ? static_cast<float>(1.0 / cfg.rescale_factor) : 1.0f;
            const float mean = static_cast<float>(cfg.image_mean[ch]) * inv_r;
            const float std = static_cast<float>(cfg.image_std[ch]) * inv_r;
            return (v - mean) / std;
        }
        return cfg.do_rescale ? v * static_cast<float>(cfg.rescale_factor) : v;
    }
    // numpy: x.astype(float64) * r -> float32, then (v - mean) / std in float32.
    const float r = cfg.do_rescale ? static_cast<float>(static_cast<double>(x) * cfg.rescale_factor) : v;
    if (!cfg.do_normalize) return r;
    return (r - static_cast<float>(cfg.image_mean[ch])) / static_cast<float>(cfg.image_std[ch]);
}

long long PixelValues::rows() const {
    long long n = 0;
    for (const auto& g : grids) n += g.patches();
    return n;
}

PixelValues preprocess_image(const RgbImageView& image, const ImageProcessorConfig& cfg, BicubicFlavor flavor) {
    if (image.width <= 0 || image.height <= 0)
        throw ModelError("preprocess_image: image " + size_str(image.height, image.width) + " is empty");
    if (image.rgb.size() != static_cast<std::size_t>(image.width) * image.height * 3)
        throw ModelError("preprocess_image: " + std::to_string(image.rgb.size()) + " bytes for an RGB image of " +
                         size_str(image.height, image.width));
    const int ps = cfg.patch_size, m = cfg.merge_size, tps = cfg.temporal_patch_size;
    int rh = image.height, rw = image.width;
    if (cfg.do_resize) {
        const auto s = smart_resize(image.height, image.width, cfg.factor(), cfg.min_pixels, cfg.max_pixels);
        rh = s[0];
        rw = s[1];
    } else if (rh % cfg.factor() != 0 || rw % cfg.factor() != 0) {
        throw ModelError("preprocess_image: image " + size_str(rh, rw) + " without resizing must be a multiple of " +
                         std::to_string(cfg.factor()) + " (patch_size * merge_size)");
    }
    const std::vector<std::uint8_t> px =
        resize_bicubic_rgb8(image.rgb, image.width, image.height, rw, rh, flavor);

    PixelValues out;
    const GridThw g{1, rh / ps, rw / ps};
    out.grids.push_back(g);
    out.row_len = 3 * tps * ps * ps;
    out.data.resize(static_cast<std::size_t>(g.patches()) * out.row_len);
    // Normalise once per pixel, channel-planar, then gather into patch rows.
    std::vector<float> plane(static_cast<std::size_t>(3) * rh * rw);
    for (int y = 0; y < rh; ++y)
        for (int x = 0; x < rw; ++x)
            for (int c = 0; c < 3; ++c)
                plane[(static_cast<std::size_t>(c) * rh + y) * rw + x] =
                    normalize_pixel(px[(static_cast<std::size_t>(y) * rw + x) * 3 + c], c, cfg, flavor);
    std::size_t row = 0;
    for (int bh = 0; bh < g.h / m; ++bh)
        for (int bw = 0; bw < g.w / m; ++bw)
            for (int mh = 0; mh < m; ++mh)
                for (int mw = 0; mw < m; ++mw, ++row) {
                    const int y0 = (bh * m + mh) * ps, x0 = (bw * m + mw) * ps;
                    float* dst = &out.data[row * static_cast<std::size_t>(out.row_len)];
                    // A still image is its own every temporal frame (HF repeats the last frame).
                    for (int c = 0; c < 3; ++c)
                        for (int tp = 0; tp < tps; ++tp)
                            for (int y = 0; y < ps; ++y) {
                                const float* src = &plane[(static_cast<std::size_t>(c) * rh + y0 + y) * rw + x0];
                                std::copy(src, src + ps, dst);
                                dst += ps;
                            }
                }
    return out;
}

PixelValues preprocess_images(std::span<const RgbImageView> images, const ImageProcessorConfig& cfg,
                              BicubicFlavor flavor) {
    PixelValues out;
    out.row_len = 3 * cfg.temporal_patch_size * cfg.patch_size * cfg.patch_size;
    for (const auto& im : images) {
        PixelValues one = preprocess_image(im, cfg, flavor);
        out.data.insert(out.data.end(), one.data.begin(), one.data.end());
        out.grids.push_back(one.grids[0]);
    }
    return out;
}

}  // namespace cadmate::model
