// Speed of the CUDA Qwen3 forward (issue 8) with random weights of a real model's shape in
// bf16 (speed does not depend on the values; default Qwen3-8B):
//   - HBM roofline: device-to-device copy bandwidth (read + write bytes / s), and
//     roofline tokens/s = bandwidth / bytes of the weights one decode step reads;
//   - batch 1: a prompt of --prompt tokens, then --new greedy decode steps (tokens/s);
//   - batch --prompts x --samples: every prompt prefilled once and forked into the samples
//     (shared KV pages), then --new greedy decode steps over all sequences at once (the
//     samples of a prompt read its pages once: lm_attention_shared), then --new / 4 more
//     with every row reading them on its own (lm_attention), for the ratio.
// Greedy picks are made on the device (no logits copy). Batch 1 runs twice in the same
// process: the decode path (lm_gemv + split attention + CUDA graphs) and the plain one
// (cuBLAS, unsplit attention, launches one by one), then a profiled pass of each batch size
// splits GPU time into GEMMs, attention and the rest. JSON on stdout, a summary on stderr.
// Usage: bench_qwen3_gpu [--shape 8b|tiny] [--prompt 128] [--new 128] [--prompts 64] [--samples 8]
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "device/device_select.hpp"

#if CADMATE_HAVE_CUDA
#include <cuda_runtime.h>

#include "kernels/common/device_buffer.hpp"
#include "kernels/common/device_info.hpp"
#include "kernels/model/qwen3_gpu.hpp"
#endif

namespace {

double now_s() {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

}  // namespace

int main(int argc, char** argv) {
    std::string shape = "8b";
    int prompt = 128, fresh = 128, prompts = 64, samples = 8;
    for (int i = 1; i + 1 < argc; i += 2) {
        const std::string k = argv[i];
        const char* v = argv[i + 1];
        if (k == "--shape") shape = v;
        else if (k == "--prompt") prompt = std::atoi(v);
        else if (k == "--new") fresh = std::atoi(v);
        else if (k == "--prompts") prompts = std::atoi(v);
        else if (k == "--samples") samples = std::atoi(v);
        else {
            std::fprintf(stderr, "bench_qwen3_gpu: unknown flag %s\n", k.c_str());
            return 2;
        }
    }
    if (!cadmate::cuda_built() || cadmate::cuda_gpus() == 0) {
        std::fprintf(stderr, "bench_qwen3_gpu: needs a CUDA build and a GPU; skipping\n");
        std::printf("{\"skipped\": \"no GPU\"}\n");
        return 0;
    }
#if CADMATE_HAVE_CUDA
    using namespace cadmate;
    model::Qwen3Config c;
    if (shape == "8b") {
        c.hidden_size = 4096, c.intermediate_size = 12288, c.num_hidden_layers = 36, c.num_attention_heads = 32;
        c.num_key_value_heads = 8, c.head_dim = 128, c.vocab_size = 151936, c.rope_theta = 1e6;
        c.max_position_embeddings = 40960, c.tie_word_embeddings = false;
    } else {
        c.hidden_size = 256, c.intermediate_size = 768, c.num_hidden_layers = 4, c.num_attention_heads = 8;
        c.num_key_value_heads = 2, c.head_dim = 32, c.vocab_size = 4096, c.rope_theta = 1e6;
        c.max_position_embeddings = 8192, c.tie_word_embeddings = true;
    }
    // Copy bandwidth: 1 GiB device to device, best of 10.
    double bw = 0;
    {
        const std::size_t n = std::size_t(1) << 30;
        gpu::DeviceBuffer a(n), b(n);
        a.fill_bytes(1, n);
        for (int i = 0; i < 12; ++i) {
            cudaDeviceSynchronize();
            const double t0 = now_s();
            cudaMemcpy(b.data(), a.data(), n, cudaMemcpyDeviceToDevice);
            cudaDeviceSynchronize();
            const double t = now_s() - t0;
            if (i >= 2) bw = std::max(bw, 2.0 * double(n) / t);
        }
    }
    gpu::Qwen3GpuOptions opt;
    opt.dtype = gpu::LmType::bf16;
    const double t_init = now_s();
    auto lm = gpu::Qwen3Gpu::random(c, opt, 7);
    cudaDeviceSynchronize();
    const double init_s = now_s() - t_init;
    const double wbytes = double(lm->weight_bytes());
    std::fprintf(stderr, "bench_qwen3_gpu: %s shape, %.2f GB of bf16 weights, KV capacity %lld tokens, copy bandwidth %.0f GB/s\n",
                 shape.c_str(), wbytes / 1e9, static_cast<long long>(lm->kv_capacity_tokens()), bw / 1e9);

    auto ids = [&](int n, int salt) {
        std::vector<model::LmStep> s;
        for (int i = 0; i < n; ++i) s.push_back({0, (i * 7919 + salt * 104729) % c.vocab_size});
        return s;
    };
    // Greedy picks on the device (forward_pick): only the tokens come back.
    const model::SamplingParams greedy{true, 1.0f, 1.0f, 0};
    auto pick = [&](const std::vector<model::LmStep>& steps, const std::vector<int>& rows, std::vector<int>* out) {
        std::vector<model::SampledToken> picked;
        lm->forward_pick(steps, rows, greedy, {}, &picked);
        out->resize(picked.size());
        for (std::size_t i = 0; i < picked.size(); ++i) (*out)[i] = picked[i].token;
    };
    std::vector<int> tok;

    // Batch 1.
    const int s1 = lm->new_sequence();
    auto pre = ids(prompt, 1);
    for (auto& s : pre) s.seq = s1;
    pick(pre, {prompt - 1}, &tok);
    for (int w = 0; w < 3; ++w) pick({{s1, tok[0]}}, {0}, &tok);
    cudaDeviceSynchronize();
    double t0 = now_s();
    for (int i = 0; i < fresh; ++i) pick({{s1, tok[0]}}, {0}, &tok);
    const double b1_s = now_s() - t0;
    // The same steps on the plain path, same sequence continued (context grows by `fresh`:
    // the attention share is small at these lengths), then a profiled pass.
    lm->set_decode_path(0, false);
    for (int w = 0; w < 3; ++w) pick({{s1, tok[0]}}, {0}, &tok);
    cudaDeviceSynchronize();
    t0 = now_s();
    for (int i = 0; i < fresh; ++i) pick({{s1, tok[0]}}, {0}, &tok);
    const double plain_s = now_s() - t0;
    lm->set_decode_path(gpu::kLmGemvMaxRows, true);
    auto profiled = [&](const std::vector<int>& seqs_, std::vector<int>& next_, int steps) {
        lm->set_profiling(true);
        std::vector<int> rows_(seqs_.size());
        for (std::size_t i = 0; i < rows_.size(); ++i) rows_[i] = static_cast<int>(i);
        for (int k = 0; k < steps; ++k) {
            std::vector<model::LmStep> st;
            for (std::size_t i = 0; i < seqs_.size(); ++i) st.push_back({seqs_[i], next_[i]});
            pick(st, rows_, &next_);
        }
        lm->set_profiling(false);
        gpu::Qwen3Gpu::Profile p = lm->profile();
        const double n = std::max(1, p.chunks);
        p.gemm_ms /= n, p.attention_ms /= n, p.other_ms /= n;
        return p;
    };
    std::vector<int> one = {s1}, one_next = {tok[0]};
    const gpu::Qwen3Gpu::Profile p1 = profiled(one, one_next, 16);
    lm->release(s1);
    const double b1_tps = fresh / b1_s, roofline_tps = bw / wbytes, plain_tps = fresh / plain_s;

    // Batch prompts x samples with shared prefixes.
    t0 = now_s();
    std::vector<model::LmStep> all;
    std::vector<int> last, base;
    for (int p = 0; p < prompts; ++p) {
        base.push_back(lm->new_sequence());
        auto s = ids(prompt, 100 + p);
        for (auto& x : s) x.seq = base.back();
        all.insert(all.end(), s.begin(), s.end());
        last.push_back(static_cast<int>(all.size()) - 1);
    }
    pick(all, last, &tok);
    std::vector<int> seqs, next;
    for (int p = 0; p < prompts; ++p)
        for (int k = 0; k < samples; ++k) {
            seqs.push_back(k == 0 ? base[p] : lm->fork(base[p]));
            next.push_back(tok[p]);
        }
    cudaDeviceSynchronize();
    const double prefill_s = now_s() - t0;
    const int B = static_cast<int>(seqs.size());
    std::vector<int> rows(B);
    for (int i = 0; i < B; ++i) rows[i] = i;
    t0 = now_s();
    for (int step = 0; step < fresh; ++step) {
        std::vector<model::LmStep> st;
        for (int i = 0; i < B; ++i) st.push_back({seqs[i], next[i]});
        pick(st, rows, &next);
    }
    cudaDeviceSynchronize();
    const double decode_s = now_s() - t0;
    const double batch_tps = double(B) * fresh / decode_s;
    const double batch_e2e_tps = double(B) * fresh / (decode_s + prefill_s);
    const gpu::Qwen3Gpu::Profile pb = profiled(seqs, next, 4);
    const std::int64_t shared_chunks = lm->shared_prefix_chunks();
    // The same batch with every row reading its prompt pages on its own (lm_attention), same
    // sequences continued for `ab` more steps: the shared-prefix attention's gain.
    const int ab = std::max(1, fresh / 4);
    lm->set_shared_prefix(false);
    cudaDeviceSynchronize();
    t0 = now_s();
    for (int step = 0; step < ab; ++step) {
        std::vector<model::LmStep> st;
        for (int i = 0; i < B; ++i) st.push_back({seqs[i], next[i]});
        pick(st, rows, &next);
    }
    cudaDeviceSynchronize();
    const double unshared_tps = double(B) * ab / (now_s() - t0);
    const gpu::Qwen3Gpu::Profile pu = profiled(seqs, next, 4);
    lm->set_shared_prefix(true);

    std::fprintf(stderr,
                 "bench_qwen3_gpu: batch 1 plain path (cuBLAS, unsplit attention, no graphs): %.1f tokens/s\n"
                 "bench_qwen3_gpu: profiled step (plain launches), batch 1: GEMM %.3f ms, attention %.3f ms, other %.3f ms; "
                 "batch %d: GEMM %.3f ms, attention %.3f ms, other %.3f ms (shared-prefix attention in %lld chunks; "
                 "without it: attention %.3f ms, %.0f tokens/s over %d more steps)\n",
                 plain_tps, p1.gemm_ms, p1.attention_ms, p1.other_ms, B, pb.gemm_ms, pb.attention_ms, pb.other_ms,
                 static_cast<long long>(shared_chunks), pu.attention_ms, unshared_tps, ab);
    std::fprintf(stderr,
                 "bench_qwen3_gpu: batch 1: %.1f tokens/s = %.1f%% of the %.1f tokens/s roofline\n"
                 "bench_qwen3_gpu: batch %d x %d: prefill %.3f s, decode %.3f s for %d steps: %.0f tokens/s decode, %.0f end to end\n",
                 b1_tps, 100 * b1_tps / roofline_tps, roofline_tps, prompts, samples, prefill_s, decode_s, fresh, batch_tps,
                 batch_e2e_tps);
    std::printf("{\"shape\": \"%s\", \"device\": \"%s\", \"weight_bytes\": %.0f, \"copy_bandwidth_Bps\": %.4g, \"init_s\": %.3f, "
                "\"prompt\": %d, \"new\": %d, \"batch1_tokens_per_s\": %.3f, \"roofline_tokens_per_s\": %.3f, "
                "\"batch1_roofline_fraction\": %.4f, \"prompts\": %d, \"samples\": %d, \"batch_prefill_s\": %.4f, "
                "\"batch_decode_s\": %.4f, \"batch_decode_tokens_per_s\": %.2f, \"batch_end_to_end_tokens_per_s\": %.2f, "
                "\"batch1_plain_tokens_per_s\": %.3f, \"profile_batch1_ms\": {\"gemm\": %.4f, \"attention\": %.4f, \"other\": %.4f}, "
                "\"profile_batch_ms\": {\"gemm\": %.4f, \"attention\": %.4f, \"other\": %.4f}, "
                "\"shared_prefix_chunks\": %lld, \"batch_unshared_decode_tokens_per_s\": %.2f, "
                "\"profile_batch_unshared_ms\": {\"gemm\": %.4f, \"attention\": %.4f, \"other\": %.4f}}\n",
                shape.c_str(), gpu::cuda_device_props(0).name.c_str(), wbytes, bw, init_s, prompt, fresh, b1_tps, roofline_tps,
                b1_tps / roofline_tps, prompts, samples, prefill_s, decode_s, batch_tps, batch_e2e_tps, plain_tps, p1.gemm_ms,
                p1.attention_ms, p1.other_ms, pb.gemm_ms, pb.attention_ms, pb.other_ms,
                static_cast<long long>(shared_chunks), unshared_tps, pu.gemm_ms, pu.attention_ms, pu.other_ms);
#endif
    return 0;
}
