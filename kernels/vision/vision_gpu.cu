// Host side of the CUDA Qwen3-VL vision encoder (kernels in vision_kernels.cu and
// vision_attention.cu): weight upload, the per-call tables (patch coordinates, position taps,
// rotary cos/sin, attention tiles: the CPU code of model/vision/vision_positions.hpp) and the
// block loop with cuBLAS GEMMs, step for step the CPU encoder's (vision_encoder_cpu.cpp):
//   x = patch GEMM + bias + interpolated positions                         [N, H] fp32
//   per block: xn = LN1(x) (T); g = xn qkv^T; qkv_t = rope(g + b) (T); att = attention (T);
//              g = att proj^T; x += g + b; xn = LN2(x); g = xn fc1^T; act = gelu_tanh(g + b);
//              g = act fc2^T; x += g + b; after a deepstack block, a merger into its output
//   merger: LN (per patch, or over the merge^2 concatenated patches), fc1, erf GELU, fc2 + b
// Kernels run on the encoder's own stream, created blocking, so DeviceBuffer's synchronous
// copies (legacy default stream) order with them.
#include "kernels/vision/vision_gpu.hpp"

#include <cublas_v2.h>
#include <cuda_runtime.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "kernels/common/cublas_gemm.cuh"
#include "kernels/common/cuda_check.cuh"
#include "kernels/common/device_buffer.hpp"
#include "kernels/common/kind_timer.cuh"
#include "kernels/model/lm_upload.hpp"
#include "kernels/vision/vision_kernels.hpp"
#include "model/common/model_error.hpp"
#include "model/qwen3/kernels.hpp"
#include "model/vision/vision_positions.hpp"

namespace cadmate::gpu {

int VisionDeviceOutput::tokens() const {
    int n = 0;
    for (int t : tokens_per_image) n += t;
    return n;
}

namespace {

constexpr float kLnEps = 1e-6f;  // every LayerNorm of the vision tower

std::size_t sz(std::int64_t a, std::int64_t b) { return static_cast<std::size_t>(a) * static_cast<std::size_t>(b); }

struct BlockBuffers {
    DeviceBuffer norm1_w, norm1_b, norm2_w, norm2_b, qkv_b, proj_b, fc1_b, fc2_b;  // fp32
    DeviceBuffer qkv, proj, fc1, fc2;                                              // T
};

struct MergerBuffers {
    bool postshuffle = false;
    DeviceBuffer norm_w, norm_b, fc1_b, fc2_b;  // fp32
    DeviceBuffer fc1, fc2;                      // T
};

// What the kernels need of the shape (the parser already refuses most of it; hand-built
// configs reach here too).
void check_config(const model::Qwen3VLVisionConfig& c) {
    if (c.hidden_size <= 0 || c.num_heads <= 0 || c.hidden_size % c.num_heads != 0 || c.intermediate_size <= 0 ||
        c.out_hidden_size <= 0 || c.spatial_merge_size <= 0 || c.patch_dim() <= 0 || c.depth < 0)
        throw model::ModelError("CUDA vision: bad config sizes");
    const int D = c.head_dim();
    if (D % 4 != 0 || D < 4 || D > 256)
        throw model::ModelError("CUDA vision: head_dim " + std::to_string(D) + " must be a multiple of 4 in [4, 256]");
    const int side = c.grid_per_side();
    if (side < 1 || side * side != c.num_position_embeddings)
        throw model::ModelError("CUDA vision: num_position_embeddings " + std::to_string(c.num_position_embeddings) +
                                " is not a square");
    for (int l : c.deepstack_visual_indexes)
        if (l < 0 || l >= c.depth) throw model::ModelError("CUDA vision: deepstack index " + std::to_string(l) + " outside the blocks");
}

void check_weights(const model::Qwen3VLVisionWeights& w) {
    check_config(w.config);
    model::check_vision_weights(w);  // the upload reads each vector whole
}

}  // namespace

struct Qwen3VLVisionGpu::Impl {
    model::Qwen3VLVisionConfig c;
    LmType dtype = LmType::bf16;
    cublasHandle_t blas = nullptr;
    cudaStream_t stream = nullptr;
    DeviceBuffer patch_w, patch_b, pos;  // T [H, P]; fp32 [H]; fp32 [positions, H]
    std::vector<BlockBuffers> blocks;
    MergerBuffers merger;
    std::vector<MergerBuffers> deepstack;
    std::vector<float> inv_freq;  // head_dim / 4 rotary frequencies
    std::size_t wbytes = 0;
    // Per-call workspace (grown on demand): pixels fp32 [N, P]; x fp32 [N, H]; g fp32 [N,
    // max(3H, I)] (every GEMM output but the mergers' last); xn, att T [N, H]; tbig T [N,
    // max(3H, I, P)] (bf16 pixels, rotated qkv, the MLP activation, the mergers' GELU).
    DeviceBuffer pix, x, g, xn, att, tbig, ints, floats;
    std::vector<DeviceBuffer> outs;  // [0] embeds, [1 + j] the j-th deepstack output, fp32 [tokens, out]

    // Profiling: an event after each kernel group, tagged with the group's kind.
    bool profiling = false;
    KindTimer timer;
    Qwen3VLVisionGpu::Profile prof;
    ~Impl() {
        if (blas) cublasDestroy(blas);
        if (stream) cudaStreamDestroy(stream);
    }
    using enum KindTimer::Kind;  // mark(kGemm) etc.
    void mark(int kind) {
        if (profiling) timer.mark(stream, kind);
    }
    void collect_profile() {
        if (profiling && timer.add_to(prof)) prof.forwards += 1;
    }

    std::size_t tb() const { return lm_type_bytes(dtype); }
    cudaDataType_t ab_type() const { return dtype == LmType::f32 ? CUDA_R_32F : CUDA_R_16BF; }

    // Y[rows, out] (fp32) = X[rows, in] W[out, in]^T.
    void gemm(const void* W, const void* X, float* Y, int out, int rows, int in) {
        gemm_xwt(blas, ab_type(), W, X, Y, out, rows, in, 0.0f);
    }

    // A patch merger over x [N, H] into dst [N / merge^2, out] fp32.
    void merge(const MergerBuffers& mb, int N, float* dst) {
        const int H = c.hidden_size, merged = H * c.merge_unit(), groups = N / c.merge_unit();
        // Patches of one merge block are consecutive rows, so [N][H] is already [groups][merged].
        if (mb.postshuffle)
            vision_layer_norm(x.as<float>(), groups, merged, mb.norm_w.as<float>(), mb.norm_b.as<float>(), kLnEps,
                              xn.data(), dtype, stream);
        else
            vision_layer_norm(x.as<float>(), N, H, mb.norm_w.as<float>(), mb.norm_b.as<float>(), kLnEps, xn.data(),
                              dtype, stream);
        mark(kOther);
        gemm(mb.fc1.data(), xn.data(), g.as<float>(), merged, groups, merged);
        mark(kGemm);
        vision_bias_gelu(g.as<float>(), mb.fc1_b.as<float>(), groups, merged, VisionGelu::erf, tbig.data(), dtype, stream);
        mark(kOther);
        gemm(mb.fc2.data(), tbig.data(), dst, c.out_hidden_size, groups, merged);
        mark(kGemm);
        lm_add_bias(dst, mb.fc2_b.as<float>(), groups, c.out_hidden_size, stream);
        mark(kOther);
    }

    VisionDeviceOutput run(std::span<const float> pixel_values, std::span<const model::GridThw> grids) {
        const int m = c.spatial_merge_size, H = c.hidden_size, D = c.head_dim(), NH = c.num_heads;
        const int I = c.intermediate_size, P = c.patch_dim(), MU = c.merge_unit(), OUT = c.out_hidden_size;
        // The CPU encoder's checks and messages.
        if (grids.empty()) throw model::ModelError("vision forward: no images");
        long long total = 0;
        VisionDeviceOutput out;
        out.out_hidden = OUT;
        std::vector<model::cpu::Segment> segments;  // one per frame of each image
        int positions = 1;                          // rows of the rotary tables: max(h, w)
        for (std::size_t i = 0; i < grids.size(); ++i) {
            const model::GridThw& gr = grids[i];
            if (gr.t <= 0 || gr.h <= 0 || gr.w <= 0 || gr.h % m != 0 || gr.w % m != 0 || gr.patches() > (1 << 24))
                throw model::ModelError("vision forward: image " + std::to_string(i) + " grid_thw (" +
                                        std::to_string(gr.t) + ", " + std::to_string(gr.h) + ", " +
                                        std::to_string(gr.w) +
                                        ") must be positive with h and w multiples of spatial_merge_size " +
                                        std::to_string(m));
            for (int f = 0; f < gr.t; ++f)
                segments.push_back({static_cast<int>(total + static_cast<long long>(f) * gr.h * gr.w), gr.h * gr.w});
            total += gr.patches();
            out.tokens_per_image.push_back(static_cast<int>(gr.patches() / MU));
            positions = std::max({positions, gr.h, gr.w});
        }
        if (total > (1 << 24) || pixel_values.size() != static_cast<std::size_t>(total) * P)
            throw model::ModelError("vision forward: pixel_values has " + std::to_string(pixel_values.size()) +
                                    " floats, want " + std::to_string(total) + " patches x " + std::to_string(P) +
                                    " (the grids' t*h*w x C*tps*ps^2)");
        const int N = static_cast<int>(total), tokens = N / MU;

        // Host tables: ints = coords [N][2] | tap rows [N][4] | tiles [n_tiles][3];
        // floats = tap weights [N][4] | cos [positions][D/4] | sin [positions][D/4].
        std::vector<int> ih;
        std::vector<float> fh;
        ih.reserve(sz(6, N));
        fh.reserve(sz(4, N));
        for (const model::GridThw& gr : grids)
            for (const auto& [r, col] : model::vision_patch_coords(gr, m)) ih.insert(ih.end(), {r, col});
        for (const model::GridThw& gr : grids) {
            for (const model::PosTaps& t : model::vision_pos_taps(gr, c.grid_per_side(), m)) {
                ih.insert(ih.end(), t.row.begin(), t.row.end());
                fh.insert(fh.end(), t.weight.begin(), t.weight.end());
            }
        }
        const std::vector<int> tiles = vision_attention_tiles(segments, D);
        const std::size_t off_taps = sz(2, N), off_tiles = sz(6, N);
        ih.insert(ih.end(), tiles.begin(), tiles.end());
        const VisionRopeTables rt = vision_rope_tables(positions, inv_freq);
        const std::size_t off_cos = fh.size(), off_sin = off_cos + rt.cos.size();
        fh.insert(fh.end(), rt.cos.begin(), rt.cos.end());
        fh.insert(fh.end(), rt.sin.begin(), rt.sin.end());
        const int n_tiles = static_cast<int>(tiles.size() / 3);

        ints.reserve(ih.size() * sizeof(int));
        ints.upload(ih.data(), ih.size() * sizeof(int));
        floats.reserve(fh.size() * sizeof(float));
        floats.upload(fh.data(), fh.size() * sizeof(float));
        pix.reserve(sz(N, P) * 4);
        pix.upload(pixel_values.data(), sz(N, P) * 4);
        x.reserve(sz(N, H) * 4);
        g.reserve(sz(N, std::max(3 * H, I)) * 4);
        xn.reserve(sz(N, H) * tb());
        att.reserve(sz(N, H) * tb());
        tbig.reserve(sz(N, std::max({3 * H, I, P})) * tb());
        const std::size_t n_ds = c.deepstack_visual_indexes.size();
        outs.resize(1 + n_ds);
        for (DeviceBuffer& o : outs) o.reserve(sz(tokens, OUT) * 4);
        const int* d_ints = ints.as<int>();
        const float* d_floats = floats.as<float>();
        const float scale = 1.0f / std::sqrt(static_cast<float>(D));

        mark(kOther);  // the start
        const void* src = pix.data();
        if (dtype != LmType::f32) {
            lm_convert_from_f32(pix.as<float>(), tbig.data(), dtype, sz(N, P), stream);
            src = tbig.data();
        }
        mark(kOther);
        gemm(patch_w.data(), src, x.as<float>(), H, N, P);
        mark(kGemm);
        vision_add_bias_pos(x.as<float>(), patch_b.as<float>(), pos.as<float>(), d_ints + off_taps, d_floats, N, H, stream);
        int produced = 0;  // deepstack outputs so far (HF appends them in block order)
        for (int l = 0; l < c.depth; ++l) {
            const BlockBuffers& B = blocks[static_cast<std::size_t>(l)];
            vision_layer_norm(x.as<float>(), N, H, B.norm1_w.as<float>(), B.norm1_b.as<float>(), kLnEps, xn.data(), dtype,
                              stream);
            mark(kOther);
            gemm(B.qkv.data(), xn.data(), g.as<float>(), 3 * H, N, H);
            mark(kGemm);
            vision_bias_rope(g.as<float>(), B.qkv_b.as<float>(), N, NH, D, d_ints, d_floats + off_cos, d_floats + off_sin,
                             tbig.data(), dtype, stream);
            mark(kOther);
            vision_segment_attention(tbig.data(), dtype, NH, D, d_ints + off_tiles, n_tiles, scale, att.data(), stream);
            mark(kAttention);
            gemm(B.proj.data(), att.data(), g.as<float>(), H, N, H);
            mark(kGemm);
            vision_bias_residual(x.as<float>(), g.as<float>(), B.proj_b.as<float>(), N, H, stream);
            vision_layer_norm(x.as<float>(), N, H, B.norm2_w.as<float>(), B.norm2_b.as<float>(), kLnEps, xn.data(), dtype,
                              stream);
            mark(kOther);
            gemm(B.fc1.data(), xn.data(), g.as<float>(), I, N, H);
            mark(kGemm);
            vision_bias_gelu(g.as<float>(), B.fc1_b.as<float>(), N, I, VisionGelu::tanh, tbig.data(), dtype, stream);
            mark(kOther);
            gemm(B.fc2.data(), tbig.data(), g.as<float>(), H, N, I);
            mark(kGemm);
            vision_bias_residual(x.as<float>(), g.as<float>(), B.fc2_b.as<float>(), N, H, stream);
            mark(kOther);
            const auto& ds = c.deepstack_visual_indexes;
            const auto it = std::find(ds.begin(), ds.end(), l);
            if (it != ds.end()) {
                merge(deepstack[static_cast<std::size_t>(it - ds.begin())], N, outs[1 + static_cast<std::size_t>(produced)].as<float>());
                ++produced;
            }
        }
        merge(merger, N, outs[0].as<float>());
        CADMATE_CUDA_CHECK(cudaStreamSynchronize(stream));
        collect_profile();
        out.embeds = outs[0].as<float>();
        for (int j = 0; j < produced; ++j) out.deepstack.push_back(outs[1 + static_cast<std::size_t>(j)].as<float>());
        return out;
    }
};

namespace {

std::unique_ptr<Qwen3VLVisionGpu::Impl> new_impl(const model::Qwen3VLVisionConfig& c, LmType t) {
    check_config(c);
    int count = 0;
    if (cudaGetDeviceCount(&count) != cudaSuccess || count == 0) throw std::runtime_error("CUDA vision: no CUDA device");
    auto m = std::make_unique<Qwen3VLVisionGpu::Impl>();
    m->c = c;
    m->dtype = t;
    CADMATE_CUDA_CHECK(cudaStreamCreate(&m->stream));  // blocking: orders with the legacy stream's copies
    cublas_check(cublasCreate(&m->blas), "cublasCreate");
    cublas_check(cublasSetStream(m->blas, m->stream), "cublasSetStream");
    m->inv_freq = model::cpu::rope_inv_freq(c.head_dim() / 2, c.rope_theta);
    return m;
}

}  // namespace

Qwen3VLVisionGpu::Qwen3VLVisionGpu(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

Qwen3VLVisionGpu::~Qwen3VLVisionGpu() = default;

Qwen3VLVisionGpu::Qwen3VLVisionGpu(const model::Qwen3VLVisionWeights& w, LmType dtype) {
    check_weights(w);
    impl_ = new_impl(w.config, dtype);
    Impl& m = *impl_;
    DeviceBuffer staging;
    auto typed = [&](const std::vector<float>& v) {
        m.wbytes += v.size() * lm_type_bytes(dtype);
        return upload_as(v, dtype, staging);
    };
    auto f32 = [&](const std::vector<float>& v) {
        m.wbytes += v.size() * 4;
        return DeviceBuffer::from(v);
    };
    m.patch_w = typed(w.patch_w);
    m.patch_b = f32(w.patch_b);
    m.pos = f32(w.pos_embed);
    for (const model::VisionBlockWeights& b : w.blocks) {
        BlockBuffers d;
        d.norm1_w = f32(b.norm1_w), d.norm1_b = f32(b.norm1_b), d.norm2_w = f32(b.norm2_w), d.norm2_b = f32(b.norm2_b);
        d.qkv_b = f32(b.qkv_b), d.proj_b = f32(b.proj_b), d.fc1_b = f32(b.fc1_b), d.fc2_b = f32(b.fc2_b);
        d.qkv = typed(b.qkv_w), d.proj = typed(b.proj_w), d.fc1 = typed(b.fc1_w), d.fc2 = typed(b.fc2_w);
        m.blocks.push_back(std::move(d));
    }
    auto merger = [&](const model::VisionMergerWeights& mw) {
        MergerBuffers d;
        d.postshuffle = mw.postshuffle_norm;
        d.norm_w = f32(mw.norm_w), d.norm_b = f32(mw.norm_b), d.fc1_b = f32(mw.fc1_b), d.fc2_b = f32(mw.fc2_b);
        d.fc1 = typed(mw.fc1_w), d.fc2 = typed(mw.fc2_w);
        return d;
    };
    m.merger = merger(w.merger);
    for (const model::VisionMergerWeights& mw : w.deepstack) m.deepstack.push_back(merger(mw));
}

std::unique_ptr<Qwen3VLVisionGpu> Qwen3VLVisionGpu::random(const model::Qwen3VLVisionConfig& c, LmType dtype,
                                                           std::uint64_t seed) {
    auto m = new_impl(c, dtype);
    std::uint64_t tensor = 0;
    auto rnd = [&](std::size_t n, LmType t) {
        DeviceBuffer b(std::max<std::size_t>(n * lm_type_bytes(t), 16));
        lm_fill_random(b.data(), t, n, 0.02f, seed * 1000003u + tensor++, nullptr);
        m->wbytes += n * lm_type_bytes(t);
        return b;
    };
    auto fill = [&](std::size_t n, float v) {
        DeviceBuffer b(std::max<std::size_t>(n * 4, 16));
        lm_fill_const(b.as<float>(), n, v, nullptr);
        m->wbytes += n * 4;
        return b;
    };
    const std::size_t H = static_cast<std::size_t>(c.hidden_size), I = static_cast<std::size_t>(c.intermediate_size);
    const std::size_t MG = H * static_cast<std::size_t>(c.merge_unit()), OUT = static_cast<std::size_t>(c.out_hidden_size);
    m->patch_w = rnd(H * static_cast<std::size_t>(c.patch_dim()), dtype);
    m->patch_b = fill(H, 0.0f);
    m->pos = rnd(static_cast<std::size_t>(c.num_position_embeddings) * H, LmType::f32);
    for (int l = 0; l < c.depth; ++l) {
        BlockBuffers d;
        d.norm1_w = fill(H, 1.0f), d.norm1_b = fill(H, 0.0f), d.norm2_w = fill(H, 1.0f), d.norm2_b = fill(H, 0.0f);
        d.qkv_b = fill(3 * H, 0.0f), d.proj_b = fill(H, 0.0f), d.fc1_b = fill(I, 0.0f), d.fc2_b = fill(H, 0.0f);
        d.qkv = rnd(3 * H * H, dtype), d.proj = rnd(H * H, dtype), d.fc1 = rnd(I * H, dtype), d.fc2 = rnd(H * I, dtype);
        m->blocks.push_back(std::move(d));
    }
    auto merger = [&](bool postshuffle) {
        MergerBuffers d;
        d.postshuffle = postshuffle;
        d.norm_w = fill(postshuffle ? MG : H, 1.0f), d.norm_b = fill(postshuffle ? MG : H, 0.0f);
        d.fc1_b = fill(MG, 0.0f), d.fc2_b = fill(OUT, 0.0f);
        d.fc1 = rnd(MG * MG, dtype), d.fc2 = rnd(OUT * MG, dtype);
        return d;
    };
    m->merger = merger(false);
    for (std::size_t k = 0; k < c.deepstack_visual_indexes.size(); ++k) m->deepstack.push_back(merger(true));
    CADMATE_CUDA_CHECK(cudaDeviceSynchronize());
    return std::unique_ptr<Qwen3VLVisionGpu>(new Qwen3VLVisionGpu(std::move(m)));
}

const model::Qwen3VLVisionConfig& Qwen3VLVisionGpu::config() const { return impl_->c; }
LmType Qwen3VLVisionGpu::dtype() const { return impl_->dtype; }
std::size_t Qwen3VLVisionGpu::weight_bytes() const { return impl_->wbytes; }
void Qwen3VLVisionGpu::set_profiling(bool on) {
    impl_->profiling = on;
    if (on) impl_->prof = Profile{};
}
Qwen3VLVisionGpu::Profile Qwen3VLVisionGpu::profile() const { return impl_->prof; }

VisionDeviceOutput Qwen3VLVisionGpu::forward_device(std::span<const float> pixel_values,
                                                    std::span<const model::GridThw> grids) {
    Impl& m = *impl_;
    try {
        return m.run(pixel_values, grids);
    } catch (...) {
        m.timer.clear();  // a half-recorded profile would pair events of two calls
        throw;
    }
}

model::VisionOutput Qwen3VLVisionGpu::forward(std::span<const float> pixel_values, std::span<const model::GridThw> grids) {
    const VisionDeviceOutput d = forward_device(pixel_values, grids);
    model::VisionOutput out;
    out.out_hidden = d.out_hidden;
    out.tokens_per_image = d.tokens_per_image;
    const std::size_t n = sz(d.tokens(), d.out_hidden);
    out.embeds.resize(n);
    CADMATE_CUDA_CHECK(cudaMemcpy(out.embeds.data(), d.embeds, n * sizeof(float), cudaMemcpyDeviceToHost));
    for (const float* p : d.deepstack) {
        out.deepstack.emplace_back(n);
        CADMATE_CUDA_CHECK(cudaMemcpy(out.deepstack.back().data(), p, n * sizeof(float), cudaMemcpyDeviceToHost));
    }
    return out;
}

}  // namespace cadmate::gpu
