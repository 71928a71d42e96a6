// The bf16 GEMMs of one Qwen3-8B decode step at `--rows` rows (issue 8's 64 prompts x 8
// samples = 512), each shape timed on the same buffers two ways: the forward's own call
// (gemm_xwt: cublasGemmEx, fp32 out, cuBLAS's default algorithm) and cuBLASLt with every
// algorithm its heuristic offers (up to 32), fp32 out and bf16 out, the fastest kept. The
// step's GEMM time is layers x (qkv + o + gate|up + down) + lm_head. Against the step time a
// throughput target allows (--target-tokens-per-s: rows / target seconds a step) it tells
// whether the target is within the GEMMs' reach at all, and how far the forward's GEMMs are
// from the best cuBLAS offers.
// JSON on stdout. Usage: bench_lm_gemm [--rows 512] [--reps 20] [--target-tokens-per-s X]
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "device/device_select.hpp"

#if CADMATE_HAVE_CUDA
#include <cublasLt.h>
#include <cuda_runtime.h>

#include "gpu_event_timing.hpp"
#include "kernels/common/cublas_gemm.cuh"
#include "kernels/common/device_buffer.hpp"
#include "kernels/common/device_info.hpp"
#include "kernels/model/lm_kernels.hpp"
#endif

using namespace cadmate;

#if CADMATE_HAVE_CUDA
namespace {

void lt_check(cublasStatus_t s, const char* what) { gpu::cublas_check(s, what); }

struct Shape {
    const char* name;
    int out, in, per_step;  // per_step: how many times a step runs it (the layers; lm_head once)
};

// Fastest cuBLASLt algorithm for Y[rows, out] = X[rows, in] W[out, in]^T (column-major:
// Y^T = W X^T, as gemm_xwt), output type `yt`; -1 when the heuristic offers none.
double best_lt_ms(cublasLtHandle_t lt, const void* W, const void* X, void* Y, cudaDataType_t yt, int out, int rows,
                  int in, void* work, size_t work_bytes, int reps, int* tried) {
    cublasLtMatmulDesc_t op;
    lt_check(cublasLtMatmulDescCreate(&op, CUBLAS_COMPUTE_32F, CUDA_R_32F), "cublasLtMatmulDescCreate");
    const cublasOperation_t ta = CUBLAS_OP_T, tb = CUBLAS_OP_N;
    lt_check(cublasLtMatmulDescSetAttribute(op, CUBLASLT_MATMUL_DESC_TRANSA, &ta, sizeof ta), "TRANSA");
    lt_check(cublasLtMatmulDescSetAttribute(op, CUBLASLT_MATMUL_DESC_TRANSB, &tb, sizeof tb), "TRANSB");
    cublasLtMatrixLayout_t a, b, c;
    lt_check(cublasLtMatrixLayoutCreate(&a, CUDA_R_16BF, in, out, in), "layout W");
    lt_check(cublasLtMatrixLayoutCreate(&b, CUDA_R_16BF, in, rows, in), "layout X");
    lt_check(cublasLtMatrixLayoutCreate(&c, yt, out, rows, out), "layout Y");
    cublasLtMatmulPreference_t pref;
    lt_check(cublasLtMatmulPreferenceCreate(&pref), "cublasLtMatmulPreferenceCreate");
    lt_check(cublasLtMatmulPreferenceSetAttribute(pref, CUBLASLT_MATMUL_PREF_MAX_WORKSPACE_BYTES, &work_bytes,
                                                  sizeof work_bytes),
             "workspace");
    std::vector<cublasLtMatmulHeuristicResult_t> algos(32);
    int found = 0;
    lt_check(cublasLtMatmulAlgoGetHeuristic(lt, op, a, b, c, c, pref, int(algos.size()), algos.data(), &found),
             "cublasLtMatmulAlgoGetHeuristic");
    const float alpha = 1.0f, beta = 0.0f;
    double best = -1;
    *tried = 0;
    for (int i = 0; i < found; ++i) {
        if (algos[i].state != CUBLAS_STATUS_SUCCESS) continue;
        bool ok = true;
        const double ms = bench::mean_gpu_ms(reps, [&] {
            ok = ok && cublasLtMatmul(lt, op, &alpha, W, a, X, b, &beta, Y, c, Y, c, &algos[i].algo, work, work_bytes,
                                      nullptr) == CUBLAS_STATUS_SUCCESS;
        });
        if (!ok) continue;
        ++*tried;
        if (best < 0 || ms < best) best = ms;
    }
    cublasLtMatmulPreferenceDestroy(pref);
    cublasLtMatrixLayoutDestroy(a);
    cublasLtMatrixLayoutDestroy(b);
    cublasLtMatrixLayoutDestroy(c);
    cublasLtMatmulDescDestroy(op);
    return best;
}

}  // namespace
#endif

int main(int argc, char** argv) {
    int rows = 512, reps = 20;
    double target = 0;
    for (int i = 1; i + 1 < argc; i += 2) {
        const std::string k = argv[i];
        if (k == "--rows") rows = std::atoi(argv[i + 1]);
        else if (k == "--reps") reps = std::atoi(argv[i + 1]);
        else if (k == "--target-tokens-per-s") target = std::atof(argv[i + 1]);
        else {
            std::fprintf(stderr, "bench_lm_gemm: unknown option %s\n", argv[i]);
            return 2;
        }
    }
    if (rows < 1 || reps < 1) {
        std::fprintf(stderr, "bench_lm_gemm: --rows and --reps must be >= 1\n");
        return 2;
    }
#if !CADMATE_HAVE_CUDA
    (void)target;
    std::fprintf(stderr, "bench_lm_gemm: built without CUDA\n");
    return 0;
#else
    if (cuda_gpus() == 0) {
        std::fprintf(stderr, "bench_lm_gemm: no CUDA device\n");
        return 0;
    }
    using gpu::DeviceBuffer;
    // Qwen3-8B: hidden 4096, intermediate 12288, 32 query and 8 key/value heads of 128, 36
    // layers, vocabulary 151,936 (untied lm_head).
    const int H = 4096, I = 12288, QKV = (32 + 2 * 8) * 128, L = 36, V = 151936;
    const Shape shapes[] = {{"qkv", QKV, H, L}, {"o", H, 32 * 128, L}, {"gate_up", 2 * I, H, L}, {"down", H, I, L},
                            {"lm_head", V, H, 1}};
    cublasHandle_t blas;
    cublasLtHandle_t lt;
    gpu::cublas_check(cublasCreate(&blas), "cublasCreate");
    lt_check(cublasLtCreate(&lt), "cublasLtCreate");
    const size_t work_bytes = size_t(32) << 20;
    DeviceBuffer work(work_bytes);
    double step_ours = 0, step_best = 0, flops = 0;
    std::string json;
    for (const Shape& s : shapes) {
        const size_t wn = size_t(s.out) * s.in;
        DeviceBuffer w(wn * 2), x(size_t(rows) * s.in * 2), y(size_t(rows) * s.out * 4);
        gpu::lm_fill_random(w.data(), gpu::LmType::bf16, wn, 0.02f, 11, nullptr);
        gpu::lm_fill_random(x.data(), gpu::LmType::bf16, size_t(rows) * s.in, 1.0f, 12, nullptr);
        const double ours =
            bench::mean_gpu_ms(reps, [&] { gpu::gemm_xwt(blas, CUDA_R_16BF, w.data(), x.data(), y.as<float>(), s.out, rows, s.in, 0.0f); });
        int tried32 = 0, tried16 = 0;
        const double lt32 = best_lt_ms(lt, w.data(), x.data(), y.data(), CUDA_R_32F, s.out, rows, s.in, work.data(),
                                       work_bytes, reps, &tried32);
        const double lt16 = best_lt_ms(lt, w.data(), x.data(), y.data(), CUDA_R_16BF, s.out, rows, s.in, work.data(),
                                       work_bytes, reps, &tried16);
        double best = ours;
        for (double v : {lt32, lt16})
            if (v > 0) best = std::min(best, v);
        const double f = 2.0 * rows * double(s.out) * s.in;
        step_ours += s.per_step * ours;
        step_best += s.per_step * best;
        flops += s.per_step * f;
        std::fprintf(stderr,
                     "bench_lm_gemm: %-7s %6d x %5d, %d rows: gemm_xwt %.1f us (%.0f TFLOP/s); cuBLASLt best of %d fp32-out "
                     "%.1f us, of %d bf16-out %.1f us\n",
                     s.name, s.out, s.in, rows, ours * 1e3, f / (ours * 1e-3) / 1e12, tried32, lt32 * 1e3, tried16,
                     lt16 * 1e3);
        char buf[320];
        std::snprintf(buf, sizeof buf,
                      "%s\"%s\": {\"gemm_xwt_us\": %.2f, \"lt_fp32_out_best_us\": %.2f, \"lt_bf16_out_best_us\": %.2f, "
                      "\"lt_algos_tried\": [%d, %d], \"gemm_xwt_tflops\": %.1f, \"per_step\": %d}",
                      json.empty() ? "" : ", ", s.name, ours * 1e3, lt32 * 1e3, lt16 * 1e3, tried32, tried16,
                      f / (ours * 1e-3) / 1e12, s.per_step);
        json += buf;
    }
    const double target_ms = target > 0 ? rows / target * 1e3 : 0;
    std::fprintf(stderr,
                 "bench_lm_gemm: a step's GEMMs (%.2f TFLOP): %.2f ms as the forward runs them (%.0f TFLOP/s), %.2f ms "
                 "with the fastest cuBLAS algorithm of each (%.0f TFLOP/s)%s\n",
                 flops / 1e12, step_ours, flops / (step_ours * 1e-3) / 1e12, step_best, flops / (step_best * 1e-3) / 1e12,
                 target > 0 ? (", target step " + std::to_string(target_ms) + " ms").c_str() : "");
    std::printf("{\"bench\": \"lm_gemm\", \"device\": \"%s\", \"rows\": %d, \"step_tflop\": %.4f, \"step_gemm_ms\": %.3f, "
                "\"step_gemm_best_ms\": %.3f, \"step_gemm_tflops\": %.1f, \"step_gemm_best_tflops\": %.1f, "
                "\"target_tokens_per_s\": %.1f, \"target_step_ms\": %.3f, \"shapes\": {%s}}\n",
                gpu::cuda_device_props(0).name.c_str(), rows, flops / 1e12, step_ours, step_best,
                flops / (step_ours * 1e-3) / 1e12, flops / (step_best * 1e-3) / 1e12, target, target_ms, json.c_str());
    cublasLtDestroy(lt);
    cublasDestroy(blas);
    return 0;
#endif
}
