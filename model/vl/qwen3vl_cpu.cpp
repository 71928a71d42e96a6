#include "model/vl/qwen3vl_cpu.hpp"

#include <algorithm>
#include <string>

#include "model/common/model_error.hpp"

namespace cadmate::model {

namespace {

Qwen3Weights load_text_weights(const std::string& dir, const Qwen3VLConfig& c) {
    const Checkpoint ckpt(dir, c.text);
    // transformers writes model.language_model.*; checkpoints from before the Qwen2-VL
    // refactor put the decoder at model.*.
    const bool nested = ckpt.has("model.language_model.embed_tokens.weight") || !ckpt.has("model.embed_tokens.weight");
    return load_qwen3_weights(ckpt, nested ? "model.language_model." : "model.");
}

}  // namespace

std::vector<ImageFeatures> split_vision_output(const VisionOutput& out, std::span<const GridThw> grids, int merge) {
    const std::size_t H = static_cast<std::size_t>(out.out_hidden);
    std::size_t total = 0;
    std::vector<std::size_t> first;
    for (const GridThw& g : grids) {
        first.push_back(total);
        total += static_cast<std::size_t>(image_token_count(g, merge));
    }
    if (out.embeds.size() != total * H)
        throw ModelError("vision output: " + std::to_string(out.embeds.size()) + " embedding floats for " +
                         std::to_string(total) + " tokens x " + std::to_string(H) + " of the grids");
    for (const auto& d : out.deepstack)
        if (d.size() != total * H) throw ModelError("vision output: a deepstack level does not match the grids");
    std::vector<ImageFeatures> images;
    for (std::size_t k = 0; k < grids.size(); ++k) {
        const std::size_t n = static_cast<std::size_t>(image_token_count(grids[k], merge));
        const auto slice = [&](const std::vector<float>& v) {
            const auto b = v.begin() + static_cast<std::ptrdiff_t>(first[k] * H);
            return std::vector<float>(b, b + static_cast<std::ptrdiff_t>(n * H));
        };
        ImageFeatures im;
        im.grid = grids[k];
        im.embeds = slice(out.embeds);
        for (const auto& d : out.deepstack) im.deepstack.push_back(slice(d));
        images.push_back(std::move(im));
    }
    return images;
}

Qwen3VLCpu::Qwen3VLCpu(Qwen3VLConfig config, Qwen3Weights text) : config_(std::move(config)), text_(std::move(text)) {
    if (text_.config().mrope_section != config_.text.mrope_section)
        throw ModelError("Qwen3VLCpu: the text weights' config has no (or another) mrope_section");
}

Qwen3VLCpu::Qwen3VLCpu(const std::string& dir) : Qwen3VLCpu(dir, load_qwen3vl_config(dir + "/config.json")) {}

Qwen3VLCpu::Qwen3VLCpu(const std::string& dir, Qwen3VLConfig config)
    : config_(std::move(config)), text_(load_text_weights(dir, config_)) {}

VisionTokenIds Qwen3VLCpu::vision_tokens() const {
    return {config_.image_token_id, config_.video_token_id, config_.vision_start_token_id, config_.vision_end_token_id,
            config_.vision.spatial_merge_size};
}

std::vector<float> Qwen3VLCpu::forward(std::span<const Chunk> chunks, std::span<const int> out_rows) const {
    const std::size_t H = static_cast<std::size_t>(config_.text.hidden_size);
    const VisionTokenIds tok = vision_tokens();
    struct State {
        int len, delta;
    };
    std::map<VlSequence*, State> state;  // each sequence as the chunks advance it
    std::vector<ForwardRow> rows;
    std::vector<int> ds_rows;
    std::vector<std::pair<const ImageFeatures*, int>> ds_src;  // (image, token) of each deepstack row
    int levels = -1;
    for (std::size_t ci = 0; ci < chunks.size(); ++ci) {
        const Chunk& ch = chunks[ci];
        if (!ch.seq) throw ModelError("forward: chunk " + std::to_string(ci) + " has no sequence");
        if (ch.ids.empty()) throw ModelError("forward: chunk " + std::to_string(ci) + " has no ids");
        State& st = state.try_emplace(ch.seq, State{ch.seq->cache.length(), ch.seq->rope_delta}).first->second;
        const int first = static_cast<int>(rows.size());
        const int base = st.len + st.delta;  // the chunk's first text position
        if (ch.images.empty()) {
            for (std::size_t i = 0; i < ch.ids.size(); ++i) {
                const int p = base + static_cast<int>(i);
                rows.push_back({&ch.seq->cache, st.len + static_cast<int>(i), {p, p, p}, ch.ids[i], nullptr});
            }
        } else {
            std::vector<GridThw> grids;
            for (const ImageFeatures* im : ch.images) {
                if (!im) throw ModelError("forward: chunk " + std::to_string(ci) + " has a null image");
                grids.push_back(im->grid);
            }
            const MropePositions m = mrope_positions(ch.ids, grids, tok);
            for (std::size_t i = 0; i < ch.ids.size(); ++i)
                rows.push_back({&ch.seq->cache,
                                st.len + static_cast<int>(i),
                                {base + m.pos[0][i], base + m.pos[1][i], base + m.pos[2][i]},
                                ch.ids[i],
                                nullptr});
            for (std::size_t k = 0; k < ch.images.size(); ++k) {
                const ImageFeatures& im = *ch.images[k];
                const int n = image_token_count(im.grid, tok.merge);
                const std::string what = "forward: chunk " + std::to_string(ci) + " image " + std::to_string(k);
                if (im.embeds.size() != static_cast<std::size_t>(n) * H)
                    throw ModelError(what + ": embeds hold " + std::to_string(im.embeds.size()) + " floats, want " +
                                     std::to_string(n) + " tokens x " + std::to_string(H));
                const int lv = static_cast<int>(im.deepstack.size());
                if (levels >= 0 && lv != levels)
                    throw ModelError(what + ": " + std::to_string(lv) + " deepstack levels, an earlier image has " +
                                     std::to_string(levels));
                levels = lv;
                for (const auto& d : im.deepstack)
                    if (d.size() != static_cast<std::size_t>(n) * H)
                        throw ModelError(what + ": a deepstack level holds " + std::to_string(d.size()) +
                                         " floats, want " + std::to_string(n) + " tokens x " + std::to_string(H));
                for (int j = 0; j < n; ++j) {
                    const int r = first + m.image_first[k] + j;
                    rows[static_cast<std::size_t>(r)].embed = im.embeds.data() + static_cast<std::size_t>(j) * H;
                    ds_rows.push_back(r);
                    ds_src.emplace_back(&im, j);
                }
            }
            st.delta += m.rope_delta;
        }
        st.len += static_cast<int>(ch.ids.size());
    }
    DeepstackInput ds;
    std::vector<float> ds_data;
    if (levels > 0) {
        const std::size_t n = ds_rows.size();
        ds_data.resize(static_cast<std::size_t>(levels) * n * H);
        for (int l = 0; l < levels; ++l)
            for (std::size_t i = 0; i < n; ++i) {
                const auto& [im, j] = ds_src[i];
                std::copy_n(im->deepstack[static_cast<std::size_t>(l)].data() + static_cast<std::size_t>(j) * H, H,
                            ds_data.data() + (static_cast<std::size_t>(l) * n + i) * H);
            }
        ds = {ds_rows, levels, ds_data.data()};
    }
    std::vector<float> logits = text_.forward(rows, out_rows, levels > 0 ? &ds : nullptr);
    for (auto& [s, st] : state) s->rope_delta = st.delta;
    return logits;
}

std::vector<float> Qwen3VLCpu::prefill(VlSequence& seq, std::span<const int> ids, std::span<const ImageFeatures> images,
                                       bool all_logits) const {
    if (ids.empty()) throw ModelError("prefill: no tokens");
    Chunk ch{&seq, ids, {}};
    for (const ImageFeatures& im : images) ch.images.push_back(&im);
    std::vector<int> out;
    for (std::size_t i = all_logits ? 0 : ids.size() - 1; i < ids.size(); ++i) out.push_back(static_cast<int>(i));
    return forward(std::span<const Chunk>(&ch, 1), out);
}

std::vector<float> Qwen3VLCpu::decode(std::span<VlSequence* const> seqs, std::span<const int> tokens) const {
    if (seqs.size() != tokens.size()) throw ModelError("decode: one token per sequence");
    std::vector<Chunk> chunks;
    std::vector<int> out;
    for (std::size_t i = 0; i < seqs.size(); ++i) {
        for (std::size_t j = 0; j < i; ++j)
            if (seqs[j] == seqs[i]) throw ModelError("decode: a sequence appears twice in one step");
        chunks.push_back({seqs[i], tokens.subspan(i, 1), {}});
        out.push_back(static_cast<int>(i));
    }
    return forward(chunks, out);
}

int Qwen3VLCpuLm::new_sequence() {
    seqs_.emplace(next_, Entry{model_.new_sequence(), {}});
    return next_++;
}

Qwen3VLCpuLm::Entry& Qwen3VLCpuLm::entry(int id) {
    const auto it = seqs_.find(id);
    if (it == seqs_.end()) throw ModelError("no live sequence " + std::to_string(id));
    return it->second;
}

const Qwen3VLCpuLm::Entry& Qwen3VLCpuLm::entry(int id) const {
    const auto it = seqs_.find(id);
    if (it == seqs_.end()) throw ModelError("no live sequence " + std::to_string(id));
    return it->second;
}

int Qwen3VLCpuLm::fork(int id) {
    Entry copy = entry(id);  // KV cache, rope delta, and the pending images' pointers
    seqs_.emplace(next_, std::move(copy));
    return next_++;
}

void Qwen3VLCpuLm::release(int id) {
    if (seqs_.erase(id) == 0) throw ModelError("no live sequence " + std::to_string(id));
}

int Qwen3VLCpuLm::length(int id) const { return entry(id).seq.cache.length(); }
int Qwen3VLCpuLm::rope_delta(int id) const { return entry(id).seq.rope_delta; }

void Qwen3VLCpuLm::queue_images(int seq, std::vector<std::shared_ptr<const ImageFeatures>> images) {
    Entry& e = entry(seq);
    for (auto& im : images) {
        if (!im) throw ModelError("queue_images: sequence " + std::to_string(seq) + ": a null image");
        e.pending.push_back(std::move(im));
    }
}

void Qwen3VLCpuLm::queue_images(int seq, std::vector<ImageFeatures> images) {
    std::vector<std::shared_ptr<const ImageFeatures>> shared;
    for (auto& im : images) shared.push_back(std::make_shared<const ImageFeatures>(std::move(im)));
    queue_images(seq, std::move(shared));
}

std::size_t Qwen3VLCpuLm::queued_images(int seq) const { return entry(seq).pending.size(); }

void Qwen3VLCpuLm::queue_images(std::vector<ImageFeatures> images) {
    for (auto& im : images) queue_.push_back(std::make_shared<const ImageFeatures>(std::move(im)));
}

std::vector<float> Qwen3VLCpuLm::forward(std::span<const LmStep> steps, std::span<const int> out_rows) {
    if (steps.empty() && out_rows.empty()) return {};  // as Qwen3CpuLm
    const VisionTokenIds tok = model_.vision_tokens();
    std::vector<int> ids(steps.size());
    for (std::size_t i = 0; i < steps.size(); ++i) ids[i] = steps[i].token;
    // Each sequence's steps become text chunks and one chunk per image run (vision_start,
    // image tokens, vision_end) holding its image, in order: Qwen3VLCpu::forward then gives
    // every image run mrope positions from the sequence's next text position and text after
    // it the position after the image's largest, exactly a scan over the whole history.
    std::vector<Qwen3VLCpu::Chunk> chunks;
    std::map<int, std::size_t> own;  // images each sequence's own queue gives this call
    std::map<int, bool> started;     // sequences that already took a chunk in this call
    std::size_t shared = 0;          // images the shared queue gives
    for (std::size_t i = 0; i < steps.size();) {
        const int sid = steps[i].seq;
        std::size_t j = i;
        while (j < steps.size() && steps[j].seq == sid) ++j;
        Entry& e = entry(sid);
        const bool fresh = e.seq.cache.length() == 0 && !started[sid];
        started[sid] = true;
        const auto piece = [&](std::size_t b, std::size_t end, const ImageFeatures* im) {
            Qwen3VLCpu::Chunk ch{&e.seq, std::span<const int>(ids).subspan(b, end - b), {}};
            if (im) ch.images.push_back(im);
            chunks.push_back(std::move(ch));
        };
        std::size_t text_from = i;
        for (std::size_t k = i + 1; k < j;) {
            if (ids[k] != tok.image || ids[k - 1] != tok.vision_start) {
                ++k;
                continue;
            }
            std::size_t r = k;
            while (r < j && ids[r] == tok.image) ++r;
            if (r >= j || ids[r] != tok.vision_end) {  // not a whole image run: text
                k = r;
                continue;
            }
            const ImageFeatures* im = nullptr;
            std::size_t& o = own[sid];
            if (o < e.pending.size()) im = e.pending[o++].get();
            else if (fresh && shared < queue_.size()) im = queue_[shared++].get();
            else
                throw ModelError("forward: sequence " + std::to_string(sid) + ": the image run at its token " +
                                 std::to_string(e.seq.cache.length() + static_cast<int>(k - i)) +
                                 " has no image queued (" + std::to_string(e.pending.size()) + " queued for it)");
            if (k - 1 > text_from) piece(text_from, k - 1, nullptr);
            piece(k - 1, r + 1, im);
            text_from = r + 1;
            k = r + 1;
        }
        if (text_from < j) piece(text_from, j, nullptr);
        i = j;
    }
    std::vector<float> logits = model_.forward(chunks, out_rows);
    for (const auto& [sid, n] : own) {
        auto& p = entry(sid).pending;
        p.erase(p.begin(), p.begin() + static_cast<std::ptrdiff_t>(n));
    }
    queue_.erase(queue_.begin(), queue_.begin() + static_cast<std::ptrdiff_t>(shared));
    return logits;
}

}  // namespace cadmate::model
