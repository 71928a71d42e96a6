// The tensor-core form of lm_attention_shared (lm_attention_shared_mma.cu): bf16 cache,
// head_dim 128; same arguments, blocks and result (to bf16 rounding of q and of the
// softmax probabilities). lm_attention_shared picks it when it applies.
#pragma once

namespace cadmate::gpu {

bool lm_shared_attention_mma_supports(int D);
void lm_attention_shared_mma(const float* q, const void* k_cache, const void* v_cache, const int* pages,
                             const int* page_off, const int* len, int page_size, int NH, int NKV, const int* block_rows,
                             const int* block_prefix, int blocks, void* out, void* stream);

}  // namespace cadmate::gpu
