// Speed of the CUDA Qwen3-VL vision encoder (issue 11) with random weights of a real vision
// tower's shape (speed does not depend on the values; default Qwen3-VL-4B's: depth 24, hidden
// 1024, 16 heads, intermediate 4096, patch 16, temporal 2, merge 2, out_hidden 2560, 2304
// position embeddings, deepstack after blocks 5, 11, 17), bf16 by default. Images of
// --image x --image pixels (448: 28 x 28 patches, 196 visual tokens each; a prompt holds 3
// standard views + a reference image = 4 images) in batches of --batches images per forward:
//   - forward_device: host pixel_values in, outputs left on the GPU (the pixel and table
//     uploads included, synchronized at the end): images/s, ms per image, prompts/s;
//   - forward: the same plus the copy of embeds and deepstack back to the host;
//   - a profiled pass: GPU time per forward split into GEMMs, attention and the rest (events
//     between kernel groups), with the TFLOP/s of the GEMMs and of the attention.
// JSON on stdout, a summary on stderr; without a CUDA build or GPU it prints a skip and exits 0.
// Usage: bench_vision_gpu [--shape 4b|tiny] [--image 448] [--batches 1,4,64] [--dtype bf16|fp32]
#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>
#include <vector>

#include "device/device_select.hpp"

#if CADMATE_HAVE_CUDA
#include "kernels/common/device_info.hpp"
#include "kernels/vision/vision_gpu.hpp"
#endif

namespace {

double now_s() {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

std::vector<int> parse_list(const std::string& s) {
    std::vector<int> out;
    std::stringstream ss(s);
    std::string item;
    while (std::getline(ss, item, ',')) out.push_back(std::atoi(item.c_str()));
    return out;
}

}  // namespace

int main(int argc, char** argv) {
    std::string shape = "4b", dtype_name = "bf16";
    int image = 448;
    std::vector<int> batches = {1, 4, 64};
    for (int i = 1; i + 1 < argc; i += 2) {
        const std::string k = argv[i];
        const char* v = argv[i + 1];
        if (k == "--shape") shape = v;
        else if (k == "--image") image = std::atoi(v);
        else if (k == "--batches") batches = parse_list(v);
        else if (k == "--dtype") dtype_name = v;
        else {
            std::fprintf(stderr, "bench_vision_gpu: unknown flag %s\n", k.c_str());
            return 2;
        }
    }
    if (!cadmate::cuda_built() || cadmate::cuda_gpus() == 0) {
        std::fprintf(stderr, "bench_vision_gpu: needs a CUDA build and a GPU; skipping\n");
        std::printf("{\"skipped\": \"no GPU\"}\n");
        return 0;
    }
#if CADMATE_HAVE_CUDA
    using namespace cadmate;
    model::Qwen3VLVisionConfig c;
    if (shape == "4b") {
        c.depth = 24, c.hidden_size = 1024, c.num_heads = 16, c.intermediate_size = 4096, c.patch_size = 16;
        c.temporal_patch_size = 2, c.spatial_merge_size = 2, c.out_hidden_size = 2560, c.num_position_embeddings = 2304;
        c.deepstack_visual_indexes = {5, 11, 17};
    } else if (shape == "tiny") {  // the shape of tests/fixtures/qwen3vl-tiny
        c.depth = 3, c.hidden_size = 32, c.num_heads = 2, c.intermediate_size = 64, c.patch_size = 16;
        c.temporal_patch_size = 2, c.spatial_merge_size = 2, c.out_hidden_size = 64, c.num_position_embeddings = 16;
        c.deepstack_visual_indexes = {0, 1};
    } else {
        std::fprintf(stderr, "bench_vision_gpu: --shape must be 4b or tiny\n");
        return 2;
    }
    const int factor = c.patch_size * c.spatial_merge_size;
    if (image <= 0 || image % factor != 0 || batches.empty() ||
        std::any_of(batches.begin(), batches.end(), [](int b) { return b <= 0; }) || (dtype_name != "bf16" && dtype_name != "fp32")) {
        std::fprintf(stderr, "bench_vision_gpu: --image must be a positive multiple of %d, --batches positive, --dtype bf16|fp32\n",
                     factor);
        return 2;
    }
    const gpu::LmType dtype = dtype_name == "bf16" ? gpu::LmType::bf16 : gpu::LmType::f32;
    const int side = image / c.patch_size, patches = side * side, tokens = patches / c.merge_unit(), P = c.patch_dim();
    const double t_init = now_s();
    auto enc = gpu::Qwen3VLVisionGpu::random(c, dtype, 7);
    const double init_s = now_s() - t_init;

    // Pixel values of the largest batch (a cheap hash; speed does not depend on them).
    const int max_b = *std::max_element(batches.begin(), batches.end());
    std::vector<float> pv(static_cast<std::size_t>(max_b) * patches * P);
    std::uint64_t z = 0x9e3779b97f4a7c15ull;
    for (float& v : pv) {
        z ^= z << 13, z ^= z >> 7, z ^= z << 17;
        v = static_cast<float>(z >> 40) * (2.0f / 16777216.0f) - 1.0f;
    }
    const double H = c.hidden_size, I = c.intermediate_size, MG = H * c.merge_unit(), OUT = c.out_hidden_size;
    std::fprintf(stderr,
                 "bench_vision_gpu: %s shape, %s, %.3f GB of weights, %dx%d images: %d patches, %d tokens each\n",
                 shape.c_str(), dtype_name.c_str(), double(enc->weight_bytes()) / 1e9, image, image, patches, tokens);

    std::string rows_json;
    for (const int B : batches) {
        const std::vector<model::GridThw> grids(static_cast<std::size_t>(B), model::GridThw{1, side, side});
        const std::span<const float> in(pv.data(), static_cast<std::size_t>(B) * patches * P);
        for (int w = 0; w < 2; ++w) enc->forward_device(in, grids);
        const int reps = B >= 64 ? 3 : B >= 4 ? 8 : 20;
        double t0 = now_s();
        for (int r = 0; r < reps; ++r) enc->forward_device(in, grids);
        const double dev_ms = (now_s() - t0) * 1e3 / reps;
        const int host_reps = std::max(1, reps / 2);
        t0 = now_s();
        for (int r = 0; r < host_reps; ++r) enc->forward(in, grids);
        const double host_ms = (now_s() - t0) * 1e3 / host_reps;
        enc->set_profiling(true);
        for (int r = 0; r < 2; ++r) enc->forward_device(in, grids);
        enc->set_profiling(false);
        gpu::Qwen3VLVisionGpu::Profile p = enc->profile();
        const double n = std::max(1, p.forwards);
        p.gemm_ms /= n, p.attention_ms /= n, p.other_ms /= n;
        // FLOPs of one forward: the GEMMs (patch embedding, blocks, the 1 + k mergers) and the
        // attention (q k^T and p v: 4 n^2 hidden per frame of n patches and block).
        const double N = double(B) * patches, T = double(B) * tokens;
        const double gemm_flops = 2 * N * P * H + c.depth * 2 * N * (4 * H * H + 2 * H * I) +
                                  double(1 + c.deepstack_visual_indexes.size()) * 2 * T * (MG * MG + MG * OUT);
        const double attn_flops = double(c.depth) * B * 4.0 * double(patches) * patches * H;
        const double ips = B / (dev_ms / 1e3);
        const double gpu_ms = p.gemm_ms + p.attention_ms + p.other_ms;
        std::fprintf(stderr,
                     "bench_vision_gpu: batch %3d: forward_device %.2f ms (%.3f ms/image, %.1f images/s, %.1f prompts/s), "
                     "with download %.2f ms; GPU %.2f ms = GEMM %.2f (%.0f TFLOP/s) + attention %.2f (%.1f TFLOP/s) + other %.2f\n",
                     B, dev_ms, dev_ms / B, ips, ips / 4, host_ms, gpu_ms, p.gemm_ms, gemm_flops / (p.gemm_ms * 1e9),
                     p.attention_ms, attn_flops / (p.attention_ms * 1e9), p.other_ms);
        char buf[1024];
        std::snprintf(buf, sizeof buf,
                      "%s{\"images\": %d, \"forward_device_ms\": %.4f, \"forward_host_ms\": %.4f, \"ms_per_image\": %.4f, "
                      "\"images_per_s\": %.2f, \"prompts_per_s\": %.2f, \"gpu_ms\": %.4f, "
                      "\"profile_ms\": {\"gemm\": %.4f, \"attention\": %.4f, \"other\": %.4f}, "
                      "\"gemm_tflops\": %.2f, \"attention_tflops\": %.2f}",
                      rows_json.empty() ? "" : ", ", B, dev_ms, host_ms, dev_ms / B, ips, ips / 4, gpu_ms, p.gemm_ms,
                      p.attention_ms, p.other_ms, gemm_flops / (p.gemm_ms * 1e9), attn_flops / (p.attention_ms * 1e9));
        rows_json += buf;
    }
    std::printf("{\"shape\": \"%s\", \"device\": \"%s\", \"dtype\": \"%s\", \"image\": %d, \"patches_per_image\": %d, "
                "\"tokens_per_image\": %d, \"weight_bytes\": %zu, \"init_s\": %.3f, \"batches\": [%s]}\n",
                shape.c_str(), gpu::cuda_device_props(0).name.c_str(), dtype_name.c_str(), image, patches, tokens,
                enc->weight_bytes(), init_s, rows_json.c_str());
#endif
    return 0;
}
