#include "kernels/common/cublas_gemm.cuh"

#include <stdexcept>
#include <string>

namespace cadmate::gpu {

void cublas_check(cublasStatus_t s, const char* what) {
    if (s != CUBLAS_STATUS_SUCCESS)
        throw std::runtime_error(std::string("cuBLAS error in ") + what + ": status " + std::to_string(int(s)));
}

void gemm_xwt(cublasHandle_t blas, cudaDataType_t ab, const void* W, const void* X, float* Y, int out, int rows,
              int in, float beta) {
    const float alpha = 1.0f;
    cublas_check(cublasGemmEx(blas, CUBLAS_OP_T, CUBLAS_OP_N, out, rows, in, &alpha, W, ab, in, X, ab, in, &beta, Y,
                              CUDA_R_32F, out, CUBLAS_COMPUTE_32F, CUBLAS_GEMM_DEFAULT),
                 "cublasGemmEx");
}

}  // namespace cadmate::gpu
