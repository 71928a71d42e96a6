// The cuBLAS GEMM the CUDA Qwen3 forward (kernels/model) and vision encoder (kernels/vision)
// both run, and the status check of their cuBLAS calls (.cu files only: it needs cuBLAS's
// headers). A failure throws std::runtime_error naming the call.
#pragma once

#include <cublas_v2.h>

namespace cadmate::gpu {

void cublas_check(cublasStatus_t s, const char* what);

// Y[rows, out] (fp32) = X[rows, in] W[out, in]^T + beta Y, W and X of type `ab` (row-major,
// HF's [out, in] weights), fp32 compute, on `blas`'s stream (cuBLAS is column-major: Y^T = W X^T).
void gemm_xwt(cublasHandle_t blas, cudaDataType_t ab, const void* W, const void* X, float* Y, int out, int rows,
              int in, float beta);

}  // namespace cadmate::gpu
