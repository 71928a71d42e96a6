// Host side of the CUDA Qwen3 forward (kernels in lm_*.cu): weight upload, the paged KV
// cache, the per-step row tables and the layer loop with cuBLAS GEMMs (lm_gemv at <= 8 rows).
// Kernels run on the model's own stream, created blocking, so DeviceBuffer's synchronous
// copies (legacy default stream) still order with them; a chunk of <= 8 rows is captured
// once per (rows, out rows, attention split) into a CUDA graph and replayed: a decode step of
// Qwen3-8B is ~330 launches, a few microseconds each when launched one by one.
#include "kernels/model/qwen3_gpu.hpp"

#include <cublas_v2.h>
#include <cuda_runtime.h>

#include <algorithm>
#include <array>
#include <map>
#include <stdexcept>
#include <string>

#include "kernels/common/cublas_gemm.cuh"
#include "kernels/common/cuda_check.cuh"
#include "kernels/common/device_buffer.hpp"
#include "kernels/common/kind_timer.cuh"
#include "kernels/model/lm_upload.hpp"
#include "model/common/model_error.hpp"
#include "model/qwen3/kernels.hpp"
#include "model/qwen3/paged_kv.hpp"
#include "model/qwen3/shared_prefix_plan.hpp"

namespace cadmate::gpu {

namespace {

std::size_t sz(std::int64_t a, std::int64_t b) { return static_cast<std::size_t>(a) * static_cast<std::size_t>(b); }

struct LayerBuffers {
    DeviceBuffer in_norm, post_norm, qn, kn;  // fp32
    DeviceBuffer qkv, o, gu, down;            // T: [(NH+2NKV)D, H], [H, NH D], [2I, H], [H, I]
    DeviceBuffer qkv_bias, o_bias;            // fp32, empty when absent
};

}  // namespace

struct Qwen3Gpu::Impl {
    model::Qwen3Config c;
    Qwen3GpuOptions opt;
    cublasHandle_t blas = nullptr;
    cudaStream_t stream = nullptr;
    int sm_count = 1;
    DeviceBuffer attn_work;  // split attention partials for chunks of <= kLmGemvMaxRows rows
    // Captured chunks: key (rows, out rows, splits, split_len); valid while the buffers it
    // baked in have not moved (reserve() reallocates when a chunk needs more).
    struct Captured {
        cudaGraphExec_t exec = nullptr;
        std::vector<const void*> buffers;
    };
    std::map<std::array<int, 4>, Captured> graphs;
    // Profiling: an event after each kernel group, tagged with the group's kind.
    bool profiling = false;
    KindTimer timer;
    Qwen3Gpu::Profile prof;
    using enum KindTimer::Kind;  // mark(kGemm) etc.
    void mark(int kind) {
        if (profiling) timer.mark(stream, kind);
    }
    void collect_profile() {
        if (profiling && timer.add_to(prof)) prof.chunks += 1;
    }
    DeviceBuffer embed, lm_head, final_norm, inv_freq;
    DeviceBuffer mrope_axis;  // [D/2] t/h/w axis of each rotary frequency (Qwen3-VL), empty for plain RoPE
    int pos_stride() const { return mrope_axis.bytes() ? 3 : 1; }
    bool tied = false;
    std::vector<LayerBuffers> layers;
    DeviceBuffer k_cache, v_cache;  // [L][slots][NKV D] of T
    std::unique_ptr<model::PagedKvBook> book;
    std::int64_t slots = 0;
    // Per-call workspace (grown on demand).
    DeviceBuffer h, xn, qkv, q, att, gu, act, xo, logits, ints, greedy_tok, greedy_lp, kept, uni, scratch;
    DeviceBuffer row_embeds;  // this chunk's embedding rows, then its DeepStack rows (fp32)
    std::size_t wbytes = 0;
    std::int64_t shared_chunks = 0;
    int shared_blocks = 0;  // this chunk's shared-prefix attention blocks (0: lm_attention); tables after the embedding rows

    int QD() const { return c.num_attention_heads * c.head_dim; }
    int KD() const { return c.num_key_value_heads * c.head_dim; }
    int QKV() const { return QD() + 2 * KD(); }
    std::size_t tb() const { return lm_type_bytes(opt.dtype); }
    cudaDataType_t ab_type() const { return opt.dtype == LmType::f32 ? CUDA_R_32F : CUDA_R_16BF; }

    // Chunks of this many rows are decode steps: lm_gemv (and a captured graph, split attention).
    bool gemv_rows(int rows) const { return rows <= opt.gemv_max_rows && rows <= kLmGemvMaxRows; }

    // Y[rows, out] (fp32) = X[rows, in] W[out, in]^T + beta Y (cuBLAS is column-major: Y^T = W X^T).
    void gemm(const void* W, const void* X, float* Y, int out, int rows, int in, float beta) {
        if (gemv_rows(rows)) {
            lm_gemv(W, X, opt.dtype, rows, out, in, beta, Y, stream);
            return;
        }
        gemm_xwt(blas, ab_type(), W, X, Y, out, rows, in, beta);
    }

    void alloc_cache() {
        const std::size_t per_token = sz(2 * c.num_hidden_layers, KD()) * tb();
        std::int64_t tokens = opt.kv_tokens;
        if (tokens <= 0) {
            std::size_t free_b = 0, total_b = 0;
            CADMATE_CUDA_CHECK(cudaMemGetInfo(&free_b, &total_b));
            tokens = static_cast<std::int64_t>(0.6 * static_cast<double>(free_b) / static_cast<double>(per_token));
            tokens = std::min<std::int64_t>(tokens, std::int64_t(1) << 22);
        }
        const int pages = static_cast<int>(std::max<std::int64_t>(1, tokens / opt.page_size));
        slots = std::int64_t(pages) * opt.page_size;
        const std::size_t bytes = sz(c.num_hidden_layers, slots) * static_cast<std::size_t>(KD()) * tb();
        k_cache = DeviceBuffer(bytes);
        v_cache = DeviceBuffer(bytes);
        book = std::make_unique<model::PagedKvBook>(pages, opt.page_size);
    }

    void* k_layer(int l) const { return static_cast<char*>(k_cache.data()) + sz(l, slots) * KD() * tb(); }
    void* v_layer(int l) const { return static_cast<char*>(v_cache.data()) + sz(l, slots) * KD() * tb(); }

    // Runs one chunk of rows (positions already reserved); the final norm and lm_head for
    // the chunk-local out rows. Returns the device logits [out.size()][V].
    // `pos` has pos_stride() ints a row; `emb` the chunk's embedding / DeepStack rows.
    struct ChunkEmbeds {
        std::vector<int> rows;     // chunk-local rows whose input is an embedding
        std::vector<float> data;   // [rows][H], then [layers][rows][H] of DeepStack
        int layers = 0;
    };
    float* run_chunk(const std::vector<int>& tokens, const std::vector<int>& pos, const std::vector<int>& slot,
                     const std::vector<int>& page_off, const std::vector<int>& len, const std::vector<int>& pages,
                     const std::vector<int>& out, const ChunkEmbeds& emb) {
        const int R = static_cast<int>(tokens.size()), O = static_cast<int>(out.size());
        const int H = c.hidden_size, I = c.intermediate_size, NH = c.num_attention_heads, NKV = c.num_key_value_heads,
                  D = c.head_dim, V = c.vocab_size;
        // Integer tables in one upload: tokens | pos | slot | page_off | len | out | pages | embedding rows.
        std::vector<int> tab;
        tab.reserve(sz(8, R) + pages.size());
        for (const auto* v : {&tokens, &pos, &slot, &page_off, &len, &out, &pages, &emb.rows})
            tab.insert(tab.end(), v->begin(), v->end());
        const int max_len = R ? *std::max_element(len.begin(), len.end()) : 0;
        const bool small = gemv_rows(R);
        const int n_pages = static_cast<int>(pages.size());
        const LmAttentionSplit split =
            small ? lm_attention_split(R, NKV, max_len, sm_count, attn_work.as<float>(), attn_work.bytes() / 4, NH, D)
                  : LmAttentionSplit{};
        // Rows that share prompt pages (forked samples): attention reads each shared prefix
        // once a block of rows when that saves a quarter of the positions read and the
        // blocks still fill the GPU (one a SM); decode chunks of <= 8 rows keep the split path.
        shared_blocks = 0;
        if (!small && opt.shared_prefix && lm_shared_attention_supports(NH, NKV, D)) {
            const model::SharedPrefixPlan plan =
                model::plan_shared_prefix(pages, page_off, len, opt.page_size, lm_shared_attention_rows_per_block(NH, NKV));
            const long fill = opt.shared_prefix_min_blocks > 0 ? opt.shared_prefix_min_blocks : sm_count;
            if (4 * plan.shared_reads_saved >= plan.positions && static_cast<long>(plan.blocks()) * NKV >= fill) {
                shared_blocks = plan.blocks();
                shared_chunks += 1;
                tab.insert(tab.end(), plan.block_rows.begin(), plan.block_rows.end());
                tab.insert(tab.end(), plan.block_prefix.begin(), plan.block_prefix.end());
            }
        }
        // Headroom (a power of two): the page lists grow every page_size tokens, and a moved
        // table would invalidate the captured graphs that read it.
        std::size_t table_bytes = 4096;
        while (table_bytes < tab.size() * sizeof(int)) table_bytes *= 2;
        ints.reserve(table_bytes);
        ints.upload(tab.data(), tab.size() * sizeof(int));

        h.reserve(sz(R, H) * 4);
        xn.reserve(sz(R, H) * tb());
        qkv.reserve(sz(R, QKV()) * 4);
        q.reserve(sz(R, QD()) * 4);
        att.reserve(sz(R, QD()) * tb());
        gu.reserve(sz(R, 2 * I) * 4);
        act.reserve(sz(R, I) * tb());
        xo.reserve(std::max<std::size_t>(sz(O, H) * tb(), 16));
        logits.reserve(std::max<std::size_t>(sz(O, V) * 4, 16));
        if (!emb.rows.empty()) {
            row_embeds.reserve(emb.data.size() * 4);
            row_embeds.upload(emb.data.data(), emb.data.size() * 4);
        }

        if (!(small && opt.graphs) || profiling || !emb.rows.empty()) {  // embedding rows: prefill, not captured
            mark(kOther);  // the start
            enqueue_chunk(R, O, split, n_pages, emb);
            collect_profile();
            return logits.as<float>();
        }
        const std::array<int, 4> key = {R, O, split.splits, split.split_len};
        const std::vector<const void*> now = {ints.data(), h.data(), xn.data(), qkv.data(), q.data(), att.data(),
                                              gu.data(), act.data(), xo.data(), logits.data(), attn_work.data()};
        auto it = graphs.find(key);
        if (it != graphs.end() && it->second.buffers != now) {
            CADMATE_CUDA_CHECK(cudaGraphExecDestroy(it->second.exec));
            graphs.erase(it);
            it = graphs.end();
        }
        if (it == graphs.end()) {
            cudaGraph_t graph = nullptr;
            CADMATE_CUDA_CHECK(cudaStreamBeginCapture(stream, cudaStreamCaptureModeThreadLocal));
            try {
                enqueue_chunk(R, O, split, n_pages, emb);
            } catch (...) {
                cudaStreamEndCapture(stream, &graph);
                if (graph) cudaGraphDestroy(graph);
                throw;
            }
            CADMATE_CUDA_CHECK(cudaStreamEndCapture(stream, &graph));
            Captured cap;
            cap.buffers = now;
            const cudaError_t e = cudaGraphInstantiate(&cap.exec, graph, 0);
            cudaGraphDestroy(graph);
            CADMATE_CUDA_CHECK(e);
            it = graphs.emplace(key, std::move(cap)).first;
        }
        CADMATE_CUDA_CHECK(cudaGraphLaunch(it->second.exec, stream));
        return logits.as<float>();
    }

    // The chunk's kernels on `stream` (the row tables already in `ints`): the layer loop,
    // then the final norm and lm_head for the out rows.
    void enqueue_chunk(int R, int O, const LmAttentionSplit& split, int n_pages, const ChunkEmbeds& emb) {
        const int H = c.hidden_size, I = c.intermediate_size, NH = c.num_attention_heads, NKV = c.num_key_value_heads,
                  D = c.head_dim, V = c.vocab_size;
        const int P = pos_stride();
        const int* d = ints.as<int>();
        const int *d_tok = d, *d_pos = d + R, *d_slot = d + (1 + P) * R, *d_off = d + (2 + P) * R,
                  *d_len = d + (3 + P) * R, *d_out = d + (4 + P) * R, *d_pages = d_out + O, *d_emb_rows = d_pages + n_pages;
        const int n_emb = static_cast<int>(emb.rows.size());
        const int* d_block_rows = d_emb_rows + n_emb;  // the shared-prefix plan, when shared_blocks > 0
        const int rows_per_block = lm_shared_attention_rows_per_block(NH, NKV);
        const float eps = static_cast<float>(c.rms_norm_eps);
        const int* d_axis = mrope_axis.bytes() ? mrope_axis.as<int>() : nullptr;

        lm_embed(embed.data(), opt.dtype, d_tok, R, H, h.as<float>(), stream);
        if (n_emb) lm_set_rows(h.as<float>(), d_emb_rows, row_embeds.as<float>(), n_emb, H, false, stream);
        for (int l = 0; l < c.num_hidden_layers; ++l) {
            LayerBuffers& L = layers[static_cast<std::size_t>(l)];
            lm_rms_norm(h.as<float>(), nullptr, R, H, L.in_norm.as<float>(), eps, xn.data(), opt.dtype, stream);
            mark(kOther);
            gemm(L.qkv.data(), xn.data(), qkv.as<float>(), QKV(), R, H, 0.0f);
            mark(kGemm);
            lm_qk_norm_rope(qkv.as<float>(), L.qkv_bias.bytes() ? L.qkv_bias.as<float>() : nullptr, R, NH, NKV, D,
                            L.qn.as<float>(), L.kn.as<float>(), eps, d_pos, P, d_axis, inv_freq.as<float>(), d_slot,
                            k_layer(l), v_layer(l), opt.dtype, q.as<float>(), stream);
            mark(kOther);
            if (shared_blocks > 0)
                lm_attention_shared(q.as<float>(), k_layer(l), v_layer(l), opt.dtype, d_pages, d_off, d_len,
                                    opt.page_size, NH, NKV, D, d_block_rows, d_block_rows + shared_blocks * rows_per_block,
                                    shared_blocks, att.data(), stream);
            else
                lm_attention(q.as<float>(), k_layer(l), v_layer(l), opt.dtype, d_pages, d_off, d_len, opt.page_size, R,
                             NH, NKV, D, att.data(), stream, split);
            mark(kAttention);
            gemm(L.o.data(), att.data(), h.as<float>(), H, R, QD(), 1.0f);
            mark(kGemm);
            if (L.o_bias.bytes()) lm_add_bias(h.as<float>(), L.o_bias.as<float>(), R, H, stream);
            lm_rms_norm(h.as<float>(), nullptr, R, H, L.post_norm.as<float>(), eps, xn.data(), opt.dtype, stream);
            mark(kOther);
            if (gemv_rows(R)) {  // decode: gate|up and SwiGLU in one pass
                lm_gemv_swiglu(L.gu.data(), xn.data(), opt.dtype, R, I, H, act.data(), stream);
                mark(kGemm);
            } else {
                gemm(L.gu.data(), xn.data(), gu.as<float>(), 2 * I, R, H, 0.0f);
                mark(kGemm);
                lm_swiglu(gu.as<float>(), R, I, act.data(), opt.dtype, stream);
                mark(kOther);
            }
            gemm(L.down.data(), act.data(), h.as<float>(), H, R, I, 1.0f);
            mark(kGemm);
            if (l < emb.layers)  // DeepStack: the image rows get layer l's visual features
                lm_set_rows(h.as<float>(), d_emb_rows, row_embeds.as<float>() + sz(1 + l, n_emb) * H, n_emb, H, true,
                            stream);
        }
        if (O > 0) {
            lm_rms_norm(h.as<float>(), d_out, O, H, final_norm.as<float>(), eps, xo.data(), opt.dtype, stream);
            mark(kOther);
            gemm((tied ? embed : lm_head).data(), xo.data(), logits.as<float>(), V, O, H, 0.0f);
            mark(kGemm);
        }
    }

    void check_row_inputs(std::span<const model::LmStep> steps, const Qwen3Gpu::RowInputs& in) const {
        if (!in.pos.empty() && in.pos.size() != steps.size())
            throw model::ModelError("forward: " + std::to_string(in.pos.size()) + " rope positions for " +
                                    std::to_string(steps.size()) + " steps");
        for (std::size_t e = 0; e < in.embed_steps.size(); ++e) {
            const int st = in.embed_steps[e];
            if (st < 0 || st >= static_cast<int>(steps.size()) || (e > 0 && st <= in.embed_steps[e - 1]))
                throw model::ModelError("forward: embedding rows must be increasing step indices");
        }
        if (!in.embed_steps.empty() && in.embeds == nullptr) throw model::ModelError("forward: embedding rows without data");
        if (in.deepstack_layers < 0 || in.deepstack_layers > c.num_hidden_layers ||
            (in.deepstack_layers > 0 && (in.deepstack == nullptr || in.embed_steps.empty())))
            throw model::ModelError("forward: DeepStack needs 0..layers layers of data for the embedding rows");
    }

    // Reserves positions for every step, then runs the steps in chunks of max_rows. `sink`
    // receives (first out index, count, device logits) per chunk.
    template <class Sink>
    void forward(std::span<const model::LmStep> steps, std::span<const int> out_rows, const Qwen3Gpu::RowInputs& in,
                 Sink&& sink) {
        check_row_inputs(steps, in);
        for (const model::LmStep& s : steps) {
            if (!book->alive(s.seq)) throw model::ModelError("forward: no live sequence " + std::to_string(s.seq));
            if (s.token < 0 || s.token >= c.vocab_size)
                throw model::ModelError("token id " + std::to_string(s.token) + " outside the model's vocab [0, " +
                                        std::to_string(c.vocab_size) + ")");
        }
        std::vector<int> sorted(out_rows.begin(), out_rows.end());
        for (std::size_t i = 0; i < sorted.size(); ++i)
            if (sorted[i] < 0 || sorted[i] >= static_cast<int>(steps.size()) || (i > 0 && sorted[i] <= sorted[i - 1]))
                throw model::ModelError("forward: out rows must be increasing step indices");
        std::map<int, int> start;  // sequence -> length before this call (for rollback)
        for (const model::LmStep& s : steps) start.emplace(s.seq, book->length(s.seq));
        std::vector<int> pos(steps.size()), slot(steps.size());
        try {
            for (std::size_t i = 0; i < steps.size(); ++i) {
                pos[i] = book->length(steps[i].seq);
                if (pos[i] >= c.max_position_embeddings)
                    throw model::ModelError("sequence longer than max_position_embeddings (" +
                                            std::to_string(c.max_position_embeddings) + ")");
                slot[i] = book->append(steps[i].seq);
            }
        } catch (...) {
            for (auto& [seq, n] : start) book->truncate(seq, n);
            throw;
        }
        std::size_t next_out = 0;
        for (std::size_t c0 = 0; c0 < steps.size(); c0 += static_cast<std::size_t>(opt.max_rows)) {
            const std::size_t c1 = std::min(steps.size(), c0 + static_cast<std::size_t>(opt.max_rows));
            std::vector<int> tokens, cpos, cslot, page_off, len, pages, out;
            std::map<int, int> off_of;  // sequence -> offset of its page list in `pages`
            for (std::size_t i = c0; i < c1; ++i) {
                const int seq = steps[i].seq;
                auto it = off_of.find(seq);
                if (it == off_of.end()) {
                    it = off_of.emplace(seq, static_cast<int>(pages.size())).first;
                    const auto& p = book->pages(seq);
                    pages.insert(pages.end(), p.begin(), p.end());
                }
                tokens.push_back(steps[i].token);
                if (in.pos.empty())
                    for (int k = 0; k < pos_stride(); ++k) cpos.push_back(pos[i]);
                else
                    for (int k = 0; k < pos_stride(); ++k) cpos.push_back(in.pos[i][static_cast<std::size_t>(k)]);
                cslot.push_back(slot[i]);
                page_off.push_back(it->second);
                len.push_back(pos[i] + 1);
            }
            const std::size_t first_out = next_out;
            while (next_out < sorted.size() && static_cast<std::size_t>(sorted[next_out]) < c1)
                out.push_back(sorted[next_out++] - static_cast<int>(c0));
            ChunkEmbeds emb;
            const std::size_t H = static_cast<std::size_t>(c.hidden_size), n_all = in.embed_steps.size();
            std::vector<std::size_t> picked;  // indices into in.embed_steps inside this chunk
            for (std::size_t e = 0; e < n_all; ++e) {
                const std::size_t st = static_cast<std::size_t>(in.embed_steps[e]);
                if (st >= c0 && st < c1) {
                    picked.push_back(e);
                    emb.rows.push_back(static_cast<int>(st - c0));
                }
            }
            if (!picked.empty()) {
                emb.layers = in.deepstack_layers;
                emb.data.reserve(picked.size() * H * static_cast<std::size_t>(1 + emb.layers));
                for (std::size_t e : picked) emb.data.insert(emb.data.end(), in.embeds + e * H, in.embeds + (e + 1) * H);
                for (int l = 0; l < emb.layers; ++l)
                    for (std::size_t e : picked) {
                        const float* src = in.deepstack + (static_cast<std::size_t>(l) * n_all + e) * H;
                        emb.data.insert(emb.data.end(), src, src + H);
                    }
            }
            const float* lg = run_chunk(tokens, cpos, cslot, page_off, len, pages, out, emb);
            sink(first_out, out.size(), lg);
        }
    }
};

Qwen3Gpu::Qwen3Gpu(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Qwen3Gpu::~Qwen3Gpu() {
    if (!impl_) return;
    for (auto& [key, cap] : impl_->graphs) cudaGraphExecDestroy(cap.exec);
    if (impl_->blas) cublasDestroy(impl_->blas);
    if (impl_->stream) cudaStreamDestroy(impl_->stream);
}

namespace {

std::vector<float> concat(std::initializer_list<const std::vector<float>*> parts) {
    std::vector<float> out;
    for (const auto* p : parts) out.insert(out.end(), p->begin(), p->end());
    return out;
}

std::unique_ptr<Qwen3Gpu::Impl> new_impl(const model::Qwen3Config& c, const Qwen3GpuOptions& opt) {
    if (opt.page_size < 1 || opt.max_rows < 1) throw model::ModelError("CUDA Qwen3: page size and max rows must be >= 1");
    if (c.head_dim % 2 != 0 || c.head_dim > 256) throw model::ModelError("CUDA Qwen3: head_dim must be even and <= 256");
    int count = 0;
    if (cudaGetDeviceCount(&count) != cudaSuccess || count == 0) throw std::runtime_error("--device cuda: no CUDA device");
    auto m = std::make_unique<Qwen3Gpu::Impl>();
    m->c = c;
    m->opt = opt;
    CADMATE_CUDA_CHECK(cudaStreamCreate(&m->stream));  // blocking: orders with the legacy stream's copies
    cublas_check(cublasCreate(&m->blas), "cublasCreate");
    cublas_check(cublasSetStream(m->blas, m->stream), "cublasSetStream");
    int dev = 0;
    CADMATE_CUDA_CHECK(cudaGetDevice(&dev));
    CADMATE_CUDA_CHECK(cudaDeviceGetAttribute(&m->sm_count, cudaDevAttrMultiProcessorCount, dev));
    // Split attention partials for up to 256 splits of the small chunks (4,096 positions at
    // 16 a split; longer rows take longer splits).
    m->attn_work = DeviceBuffer(lm_attention_work_floats(kLmGemvMaxRows, c.num_attention_heads, c.head_dim, 256) * 4);
    const std::vector<float> inv = model::cpu::rope_inv_freq(c.head_dim, c.rope_theta);
    m->inv_freq = DeviceBuffer::from(inv);
    if (!c.mrope_section.empty()) {  // Qwen3-VL's text model: interleaved MRoPE
        if (c.mrope_section.size() != 3) throw model::ModelError("CUDA Qwen3: mrope_section must have 3 entries");
        const std::array<int, 3> sec = {c.mrope_section[0], c.mrope_section[1], c.mrope_section[2]};
        std::vector<int> axis(static_cast<std::size_t>(c.head_dim / 2));
        for (std::size_t j = 0; j < axis.size(); ++j) axis[j] = model::cpu::mrope_axis(static_cast<int>(j), sec);
        m->mrope_axis = DeviceBuffer::from(axis);
    }
    return m;
}

}  // namespace

Qwen3Gpu::Qwen3Gpu(const model::Qwen3Weights& w, const Qwen3GpuOptions& opt) : impl_(new_impl(w.config, opt)) {
    Impl& m = *impl_;
    const LmType t = opt.dtype;
    DeviceBuffer staging;
    m.embed = upload_as(w.embed, t, staging);
    m.tied = w.tied;
    if (!w.tied) m.lm_head = upload_as(w.lm_head, t, staging);
    m.final_norm = DeviceBuffer::from(w.final_norm);
    m.wbytes = (w.embed.size() + w.lm_head.size()) * lm_type_bytes(t);
    for (const model::Qwen3LayerWeights& L : w.layers) {
        LayerBuffers b;
        b.in_norm = DeviceBuffer::from(L.input_norm);
        b.post_norm = DeviceBuffer::from(L.post_norm);
        b.qn = DeviceBuffer::from(L.q_norm);
        b.kn = DeviceBuffer::from(L.k_norm);
        b.qkv = upload_as(concat({&L.q_proj, &L.k_proj, &L.v_proj}), t, staging);
        b.o = upload_as(L.o_proj, t, staging);
        b.gu = upload_as(concat({&L.gate_proj, &L.up_proj}), t, staging);
        b.down = upload_as(L.down_proj, t, staging);
        if (!L.q_bias.empty() || !L.k_bias.empty() || !L.v_bias.empty()) {
            std::vector<float> qb = L.q_bias, kb = L.k_bias, vb = L.v_bias;
            qb.resize(sz(m.c.num_attention_heads, m.c.head_dim), 0.f);
            kb.resize(static_cast<std::size_t>(m.KD()), 0.f);
            vb.resize(static_cast<std::size_t>(m.KD()), 0.f);
            b.qkv_bias = DeviceBuffer::from(concat({&qb, &kb, &vb}));
        }
        if (!L.o_bias.empty()) b.o_bias = DeviceBuffer::from(L.o_bias);
        m.wbytes += (L.q_proj.size() + L.k_proj.size() + L.v_proj.size() + L.o_proj.size() + L.gate_proj.size() +
                     L.up_proj.size() + L.down_proj.size()) * lm_type_bytes(t);
        m.layers.push_back(std::move(b));
    }
    m.alloc_cache();
}

std::unique_ptr<Qwen3Gpu> Qwen3Gpu::random(const model::Qwen3Config& c, const Qwen3GpuOptions& opt, std::uint64_t seed) {
    auto m = new_impl(c, opt);
    const LmType t = opt.dtype;
    const std::size_t tb = lm_type_bytes(t);
    std::uint64_t tensor = 0;
    auto rnd = [&](std::size_t n) {
        DeviceBuffer b(std::max<std::size_t>(n * tb, 16));
        lm_fill_random(b.data(), t, n, 0.02f, seed * 1000003u + tensor++, nullptr);
        m->wbytes += n * tb;
        return b;
    };
    auto ones = [&](std::size_t n) {
        DeviceBuffer b(n * 4);
        lm_fill_const(b.as<float>(), n, 1.0f, nullptr);
        return b;
    };
    const std::size_t H = static_cast<std::size_t>(c.hidden_size), I = static_cast<std::size_t>(c.intermediate_size),
                      V = static_cast<std::size_t>(c.vocab_size);
    m->embed = rnd(V * H);
    m->tied = c.tie_word_embeddings;
    if (!m->tied) m->lm_head = rnd(V * H);
    m->final_norm = ones(H);
    for (int l = 0; l < c.num_hidden_layers; ++l) {
        LayerBuffers b;
        b.in_norm = ones(H);
        b.post_norm = ones(H);
        b.qn = ones(static_cast<std::size_t>(c.head_dim));
        b.kn = ones(static_cast<std::size_t>(c.head_dim));
        b.qkv = rnd(static_cast<std::size_t>(m->QKV()) * H);
        b.o = rnd(H * static_cast<std::size_t>(m->QD()));
        b.gu = rnd(2 * I * H);
        b.down = rnd(H * I);
        m->layers.push_back(std::move(b));
    }
    CADMATE_CUDA_CHECK(cudaDeviceSynchronize());
    m->alloc_cache();
    return std::unique_ptr<Qwen3Gpu>(new Qwen3Gpu(std::move(m)));
}

const model::Qwen3Config& Qwen3Gpu::config() const { return impl_->c; }
int Qwen3Gpu::new_sequence() { return impl_->book->create(); }
int Qwen3Gpu::length(int seq) const { return impl_->book->length(seq); }
void Qwen3Gpu::release(int seq) { impl_->book->release(seq); }
std::size_t Qwen3Gpu::weight_bytes() const { return impl_->wbytes; }
void Qwen3Gpu::set_decode_path(int gemv_max_rows, bool graphs) {
    impl_->opt.gemv_max_rows = gemv_max_rows;
    impl_->opt.graphs = graphs;
}
void Qwen3Gpu::set_shared_prefix(bool on) { impl_->opt.shared_prefix = on; }
void Qwen3Gpu::set_profiling(bool on) {
    impl_->profiling = on;
    if (on) impl_->prof = Profile{};
}
Qwen3Gpu::Profile Qwen3Gpu::profile() const { return impl_->prof; }
std::int64_t Qwen3Gpu::kv_capacity_tokens() const { return impl_->slots; }
std::int64_t Qwen3Gpu::shared_prefix_chunks() const { return impl_->shared_chunks; }
int Qwen3Gpu::free_kv_pages() const { return impl_->book->free_pages(); }

int Qwen3Gpu::fork(int seq) {
    Impl& m = *impl_;
    std::vector<model::PageCopy> copies;
    const int child = m.book->fork(seq, &copies);
    const std::size_t row = static_cast<std::size_t>(m.KD()) * m.tb();
    for (const model::PageCopy& cp : copies)
        for (int l = 0; l < m.c.num_hidden_layers; ++l)
            for (void* base : {m.k_layer(l), m.v_layer(l)}) {
                char* b = static_cast<char*>(base);
                CADMATE_CUDA_CHECK(cudaMemcpy(b + sz(cp.dst, m.opt.page_size) * row, b + sz(cp.src, m.opt.page_size) * row,
                                              sz(cp.slots, 1) * row, cudaMemcpyDeviceToDevice));
            }
    return child;
}

std::vector<float> Qwen3Gpu::forward(std::span<const model::LmStep> steps, std::span<const int> out_rows) {
    return forward_rows(steps, out_rows, RowInputs{});
}

bool Qwen3Gpu::forward_pick(std::span<const model::LmStep> steps, std::span<const int> out_rows,
                            const model::SamplingParams& p, std::span<const double> uniforms,
                            std::vector<model::SampledToken>* picked) {
    return forward_pick_rows(steps, out_rows, p, uniforms, picked, RowInputs{});
}

std::vector<float> Qwen3Gpu::forward_rows(std::span<const model::LmStep> steps, std::span<const int> out_rows,
                                          const RowInputs& in) {
    // Logits come back in out_rows' order; forward() runs them sorted.
    std::vector<int> order(out_rows.size());
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
    std::sort(order.begin(), order.end(), [&](int a, int b) { return out_rows[static_cast<std::size_t>(a)] < out_rows[static_cast<std::size_t>(b)]; });
    std::vector<int> sorted(out_rows.size());
    for (std::size_t i = 0; i < order.size(); ++i) sorted[i] = out_rows[static_cast<std::size_t>(order[i])];
    const std::size_t V = static_cast<std::size_t>(impl_->c.vocab_size);
    std::vector<float> logits(out_rows.size() * V), chunk;
    impl_->forward(steps, sorted, in, [&](std::size_t first, std::size_t n, const float* dev) {
        chunk.resize(n * V);
        if (n) CADMATE_CUDA_CHECK(cudaMemcpy(chunk.data(), dev, n * V * sizeof(float), cudaMemcpyDeviceToHost));
        for (std::size_t k = 0; k < n; ++k)
            std::copy_n(chunk.data() + k * V, V, logits.data() + static_cast<std::size_t>(order[first + k]) * V);
    });
    return logits;
}

bool Qwen3Gpu::forward_pick_rows(std::span<const model::LmStep> steps, std::span<const int> out_rows,
                                 const model::SamplingParams& p, std::span<const double> uniforms,
                                 std::vector<model::SampledToken>* picked, const RowInputs& in) {
    Impl& m = *impl_;
    model::validate(p);
    if (!p.greedy && uniforms.size() != out_rows.size()) throw model::ModelError("forward_pick: one uniform per out row");
    const std::size_t n_out = out_rows.size(), V = static_cast<std::size_t>(m.c.vocab_size);
    picked->assign(n_out, model::SampledToken{});
    m.greedy_tok.reserve(std::max<std::size_t>(n_out * 4, 16));
    m.greedy_lp.reserve(std::max<std::size_t>(n_out * 4, 16));
    m.kept.reserve(std::max<std::size_t>(n_out * 4, 16));
    if (!p.greedy) {
        m.uni.reserve(std::max<std::size_t>(n_out * 8, 16));
        if (n_out) m.uni.upload(uniforms.data(), n_out * 8);
    }
    std::vector<int> tok;
    std::vector<float> lp, km;
    m.forward(steps, out_rows, in, [&](std::size_t first, std::size_t n, const float* dev) {
        if (!n) return;
        if (p.greedy) {
            lm_argmax(dev, static_cast<int>(n), m.c.vocab_size, m.greedy_tok.as<int>(), m.greedy_lp.as<float>(), m.stream);
        } else {
            m.scratch.reserve(n * V * 4);
            lm_sample(dev, static_cast<int>(n), m.c.vocab_size, p.temperature, p.top_k, p.top_p,
                      m.uni.as<double>() + first, m.scratch.as<float>(), m.greedy_tok.as<int>(), m.greedy_lp.as<float>(),
                      m.kept.as<float>(), m.stream);
        }
        tok.resize(n), lp.resize(n), km.assign(n, 1.0f);
        CADMATE_CUDA_CHECK(cudaMemcpy(tok.data(), m.greedy_tok.data(), n * 4, cudaMemcpyDeviceToHost));
        CADMATE_CUDA_CHECK(cudaMemcpy(lp.data(), m.greedy_lp.data(), n * 4, cudaMemcpyDeviceToHost));
        if (!p.greedy) CADMATE_CUDA_CHECK(cudaMemcpy(km.data(), m.kept.data(), n * 4, cudaMemcpyDeviceToHost));
        for (std::size_t k = 0; k < n; ++k) (*picked)[first + k] = {tok[k], lp[k], km[k]};
    });
    return true;
}

}  // namespace cadmate::gpu
