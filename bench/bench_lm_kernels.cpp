// Kernel-level timings of the CUDA Qwen3 forward's hot kernels at Qwen3-8B's shapes (issue
// 8), one layer's worth each, so a change to one kernel is measured alone (and ncu can pick
// it by name):
//   - attention of a decode step of --prompts x --samples rows (the samples forked from their
//     prompt: --prompt shared positions, --own positions each), bf16 cache, NH 32 / NKV 8 /
//     D 128: lm_attention (every row reads its pages) and lm_attention_shared (the plan's
//     blocks read a prompt's pages once) on tensor cores and on CUDA cores, with the max
//     difference of the tensor-core result to lm_attention's;
//   - batch-1 decode attention over the first row's positions, split as the decode path
//     splits it and unsplit;
//   - lm_gemv at batch 1 for the layer's four weight shapes (qkv, o, gate|up, down), and
//     gate|up fused with SwiGLU (lm_gemv_swiglu): time and bytes / s (weights read once).
// JSON on stdout. Usage: bench_lm_kernels [--prompts 64] [--samples 8] [--prompt 128] [--own 128] [--reps 20]
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "device/device_select.hpp"
#include "model/qwen3/paged_kv.hpp"
#include "model/qwen3/shared_prefix_plan.hpp"

#if CADMATE_HAVE_CUDA
#include <cuda_runtime.h>

#include "gpu_event_timing.hpp"
#include "kernels/common/device_buffer.hpp"
#include "kernels/common/device_info.hpp"
#include "kernels/model/lm_kernels.hpp"
#endif

using namespace cadmate;

int main(int argc, char** argv) {
    int prompts = 64, samples = 8, prompt = 128, own = 128, reps = 20;
    for (int i = 1; i + 1 < argc; i += 2) {
        const std::string k = argv[i];
        const int v = std::atoi(argv[i + 1]);
        if (k == "--prompts") prompts = v;
        else if (k == "--samples") samples = v;
        else if (k == "--prompt") prompt = v;
        else if (k == "--own") own = v;
        else if (k == "--reps") reps = v;
        else {
            std::fprintf(stderr, "bench_lm_kernels: unknown option %s\n", argv[i]);
            return 2;
        }
    }
#if !CADMATE_HAVE_CUDA
    (void)prompts, (void)samples, (void)prompt, (void)own, (void)reps;
    std::fprintf(stderr, "bench_lm_kernels: built without CUDA\n");
    return 0;
#else
    if (cuda_gpus() == 0) {
        std::fprintf(stderr, "bench_lm_kernels: no CUDA device\n");
        return 0;
    }
    using gpu::DeviceBuffer;
    const int NH = 32, NKV = 8, D = 128, H = 4096, I = 12288, page = 16;
    const gpu::LmType t = gpu::LmType::bf16;
    // The step's tables, as the forward builds them after prefill + forks + `own` decode steps.
    const int pages_n = prompts * ((prompt + page - 1) / page + samples * ((own + page) / page + 1)) + 16;
    model::PagedKvBook book(pages_n, page);
    std::vector<int> seqs;
    for (int p = 0; p < prompts; ++p) {
        const int base = book.create();
        for (int i = 0; i < prompt; ++i) book.append(base);
        std::vector<model::PageCopy> copies;
        seqs.push_back(base);
        for (int s = 1; s < samples; ++s) seqs.push_back(book.fork(base, &copies));
    }
    std::vector<int> lens;
    for (int q : seqs) {
        for (int i = 0; i <= own; ++i) book.append(q);  // own positions + this step's
        lens.push_back(book.length(q));
    }
    const model::StepPages step = model::step_pages(book, seqs, lens);
    const std::vector<int>&pages = step.pages, &off = step.page_off, &len = step.len;
    const int R = static_cast<int>(seqs.size());
    const model::SharedPrefixPlan plan =
        model::plan_shared_prefix(pages, off, len, page, gpu::lm_shared_attention_rows_per_block(NH, NKV));
    std::vector<int> table = plan.block_rows;
    table.insert(table.end(), plan.block_prefix.begin(), plan.block_prefix.end());
    const std::size_t slots = static_cast<std::size_t>(pages_n) * page, KD = NKV * D;
    DeviceBuffer kc(slots * KD * 2), vc(slots * KD * 2), q(static_cast<std::size_t>(R) * NH * D * 4),
        out_a(static_cast<std::size_t>(R) * NH * D * 2), out_b(static_cast<std::size_t>(R) * NH * D * 2);
    gpu::lm_fill_random(kc.data(), t, slots * KD, 1.0f, 1, nullptr);
    gpu::lm_fill_random(vc.data(), t, slots * KD, 1.0f, 2, nullptr);
    gpu::lm_fill_random(q.data(), gpu::LmType::f32, static_cast<std::size_t>(R) * NH * D, 1.0f, 3, nullptr);
    DeviceBuffer dp = DeviceBuffer::from(pages), doff = DeviceBuffer::from(off), dlen = DeviceBuffer::from(len),
                 dtab = DeviceBuffer::from(table);
    auto time_ms = [&](auto&& f) { return bench::mean_gpu_ms(reps, f); };
    const double plain_ms = time_ms([&] {
        gpu::lm_attention(q.as<float>(), kc.data(), vc.data(), t, dp.as<int>(), doff.as<int>(), dlen.as<int>(), page, R,
                          NH, NKV, D, out_a.data(), nullptr);
    });
    const double shared_ms = time_ms([&] {
        gpu::lm_attention_shared(q.as<float>(), kc.data(), vc.data(), t, dp.as<int>(), doff.as<int>(), dlen.as<int>(),
                                 page, NH, NKV, D, dtab.as<int>(), dtab.as<int>() + plan.blocks() * plan.rows_per_block,
                                 plan.blocks(), out_b.data(), nullptr);
    });
    gpu::lm_shared_attention_tensor_cores() = false;
    const double shared_cc_ms = time_ms([&] {
        gpu::lm_attention_shared(q.as<float>(), kc.data(), vc.data(), t, dp.as<int>(), doff.as<int>(), dlen.as<int>(),
                                 page, NH, NKV, D, dtab.as<int>(), dtab.as<int>() + plan.blocks() * plan.rows_per_block,
                                 plan.blocks(), out_b.data(), nullptr);
    });
    gpu::lm_shared_attention_tensor_cores() = true;
    const double shared_ms_again = time_ms([&] {
        gpu::lm_attention_shared(q.as<float>(), kc.data(), vc.data(), t, dp.as<int>(), doff.as<int>(), dlen.as<int>(),
                                 page, NH, NKV, D, dtab.as<int>(), dtab.as<int>() + plan.blocks() * plan.rows_per_block,
                                 plan.blocks(), out_b.data(), nullptr);
    });
    (void)shared_ms_again;  // leaves the tensor-core result in out_b for the comparison
    std::vector<std::uint16_t> a(static_cast<std::size_t>(R) * NH * D), b(a.size());
    out_a.download(a.data(), a.size() * 2);
    out_b.download(b.data(), b.size() * 2);
    double max_diff = 0;
    for (std::size_t i = 0; i < a.size(); ++i) {
        float fa, fb;
        const std::uint32_t ua = std::uint32_t(a[i]) << 16, ub = std::uint32_t(b[i]) << 16;
        std::memcpy(&fa, &ua, 4);
        std::memcpy(&fb, &ub, 4);
        max_diff = std::max(max_diff, static_cast<double>(std::fabs(fa - fb)));
    }
    // Bytes the cache reads need at least: every distinct position's key and value once.
    long long positions = 0;
    for (int r = 0; r < R; ++r) positions += len[r];
    const double kv_row = 2.0 * KD * 2;  // key + value of one position, bf16
    const double unique_bytes = (static_cast<double>(prompts) * prompt + (positions - static_cast<double>(R) * prompt)) * kv_row;

    // Batch-1 decode attention: the first row alone (its len[0] positions), split as the
    // decode path splits it (lm_attention_split), and unsplit.
    const int sms = gpu::cuda_device_props(0).sm_count;
    DeviceBuffer work(gpu::lm_attention_work_floats(1, NH, D, 256) * 4);
    const gpu::LmAttentionSplit sp =
        gpu::lm_attention_split(1, NKV, len[0], sms, work.as<float>(), work.bytes() / 4, NH, D);
    const double b1_split_ms = time_ms([&] {
        gpu::lm_attention(q.as<float>(), kc.data(), vc.data(), t, dp.as<int>(), doff.as<int>(), dlen.as<int>(), page, 1,
                          NH, NKV, D, out_a.data(), nullptr, sp);
    });
    const double b1_plain_ms = time_ms([&] {
        gpu::lm_attention(q.as<float>(), kc.data(), vc.data(), t, dp.as<int>(), doff.as<int>(), dlen.as<int>(), page, 1,
                          NH, NKV, D, out_a.data(), nullptr);
    });
    std::fprintf(stderr, "bench_lm_kernels: batch-1 attention over %d positions: %.2f us in %d splits of %d, %.2f us unsplit\n",
                 len[0], b1_split_ms * 1e3, sp.splits, sp.split_len, b1_plain_ms * 1e3);

    // GEMV at batch 1.
    struct Shape {
        const char* name;
        int out, in;
    };
    const Shape shapes[] = {{"qkv", (NH + 2 * NKV) * D, H}, {"o", H, NH * D}, {"gate_up", 2 * I, H}, {"down", H, I}};
    std::string gemv_json;
    for (const Shape& s : shapes) {
        const std::size_t wn = static_cast<std::size_t>(s.out) * s.in;
        DeviceBuffer w(wn * 2), x(static_cast<std::size_t>(s.in) * 2), y(static_cast<std::size_t>(s.out) * 4);
        gpu::lm_fill_random(w.data(), t, wn, 0.02f, 4, nullptr);
        gpu::lm_fill_random(x.data(), t, s.in, 1.0f, 5, nullptr);
        const double ms = time_ms([&] { gpu::lm_gemv(w.data(), x.data(), t, 1, s.out, s.in, 0.0f, y.as<float>(), nullptr); });
        char buf[256];
        std::snprintf(buf, sizeof buf, "%s\"%s\": {\"ms\": %.5f, \"GBps\": %.1f}", gemv_json.empty() ? "" : ", ", s.name, ms,
                      wn * 2 / (ms * 1e-3) / 1e9);
        gemv_json += buf;
        if (std::string(s.name) == "gate_up") {  // and fused with SwiGLU (what the decode path runs)
            DeviceBuffer act(static_cast<std::size_t>(I) * 2);
            const double fms = time_ms([&] { gpu::lm_gemv_swiglu(w.data(), x.data(), t, 1, I, s.in, act.data(), nullptr); });
            std::snprintf(buf, sizeof buf, ", \"gate_up_swiglu\": {\"ms\": %.5f, \"GBps\": %.1f}", fms,
                          wn * 2 / (fms * 1e-3) / 1e9);
            gemv_json += buf;
            std::fprintf(stderr, "bench_lm_kernels: gemv gate_up + SwiGLU fused: %.2f us, %.0f GB/s\n", fms * 1e3,
                         wn * 2 / (fms * 1e-3) / 1e9);
        }
        std::fprintf(stderr, "bench_lm_kernels: gemv %s %d x %d: %.2f us, %.0f GB/s\n", s.name, s.out, s.in, ms * 1e3,
                     wn * 2 / (ms * 1e-3) / 1e9);
    }
    std::fprintf(stderr,
                 "bench_lm_kernels: attention, %d rows (%d prompts x %d samples, %d shared + %d own positions): "
                 "lm_attention %.1f us, lm_attention_shared %.1f us on tensor cores (%.2fx; %d blocks), %.1f us on "
                 "CUDA cores, max |diff| %.3g; distinct K/V bytes %.1f MB\n",
                 R, prompts, samples, prompt, own, plain_ms * 1e3, shared_ms * 1e3, plain_ms / shared_ms, plan.blocks(),
                 shared_cc_ms * 1e3, max_diff, unique_bytes / 1e6);
    std::printf("{\"bench\": \"lm_kernels\", \"device\": \"%s\", \"rows\": %d, \"prompt\": %d, \"own\": %d, "
                "\"attention_us\": %.2f, \"attention_shared_us\": %.2f, \"attention_shared_cuda_cores_us\": %.2f, "
                "\"shared_speedup\": %.3f, "
                "\"shared_max_abs_diff\": %.4g, \"distinct_kv_MB\": %.2f, \"shared_GBps_of_distinct\": %.1f, "
                "\"batch1_attention_us\": %.2f, \"batch1_attention_splits\": %d, \"batch1_attention_unsplit_us\": %.2f, "
                "\"gemv\": {%s}}\n",
                gpu::cuda_device_props(0).name.c_str(), R, prompt, own, plain_ms * 1e3, shared_ms * 1e3,
                shared_cc_ms * 1e3, plain_ms / shared_ms, max_diff, unique_bytes / 1e6, unique_bytes / (shared_ms * 1e-3) / 1e9,
                b1_split_ms * 1e3, sp.splits, b1_plain_ms * 1e3, gemv_json.c_str());
    return 0;
#endif
}
