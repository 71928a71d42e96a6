#include "model/vl/qwen3vl_lm.hpp"

#include <string>

#include "model/common/model_error.hpp"

namespace cadmate::model {

int Qwen3VLLm::new_sequence() {
    seqs_.emplace(next_, Entry{backend_.new_sequence(), 0, {}});
    return next_++;
}

Qwen3VLLm::Entry& Qwen3VLLm::entry(int id) {
    const auto it = seqs_.find(id);
    if (it == seqs_.end()) throw ModelError("no live sequence " + std::to_string(id));
    return it->second;
}

const Qwen3VLLm::Entry& Qwen3VLLm::entry(int id) const {
    const auto it = seqs_.find(id);
    if (it == seqs_.end()) throw ModelError("no live sequence " + std::to_string(id));
    return it->second;
}

int Qwen3VLLm::fork(int id) {
    Entry copy = entry(id);  // rope delta and the pending images' pointers
    copy.backend_seq = backend_.fork(copy.backend_seq);
    seqs_.emplace(next_, std::move(copy));
    return next_++;
}

void Qwen3VLLm::release(int id) {
    backend_.release(entry(id).backend_seq);
    seqs_.erase(id);
}

int Qwen3VLLm::length(int id) const { return backend_.length(entry(id).backend_seq); }
int Qwen3VLLm::rope_delta(int id) const { return entry(id).rope_delta; }

void Qwen3VLLm::queue_images(int seq, std::vector<std::shared_ptr<const ImageFeatures>> images) {
    Entry& e = entry(seq);
    for (auto& im : images) {
        if (!im) throw ModelError("queue_images: sequence " + std::to_string(seq) + ": a null image");
        e.pending.push_back(std::move(im));
    }
}

void Qwen3VLLm::queue_images(int seq, std::vector<ImageFeatures> images) {
    std::vector<std::shared_ptr<const ImageFeatures>> shared;
    for (auto& im : images) shared.push_back(std::make_shared<const ImageFeatures>(std::move(im)));
    queue_images(seq, std::move(shared));
}

std::size_t Qwen3VLLm::queued_images(int seq) const { return entry(seq).pending.size(); }

void Qwen3VLLm::queue_images(std::vector<ImageFeatures> images) {
    for (auto& im : images) queue_.push_back(std::make_shared<const ImageFeatures>(std::move(im)));
}

Qwen3VLLm::Prepared Qwen3VLLm::prepare(std::span<const LmStep> steps) const {
    const VisionTokenIds tok = vision_token_ids(config_);
    std::vector<int> ids(steps.size());
    for (std::size_t i = 0; i < steps.size(); ++i) ids[i] = steps[i].token;
    // Each sequence's steps become text chunks and one chunk per image run (vision_start,
    // image tokens, vision_end) holding its image, in order: the plan then gives every image
    // run mrope positions from the sequence's next text position and text after it the
    // position after the image's largest, exactly a scan over the whole history.
    Prepared out;
    std::vector<VlPlanChunk> chunks;
    std::map<int, VlSeqState> before;
    std::map<int, bool> started;  // sequences that already took a chunk in this call
    for (std::size_t i = 0; i < steps.size();) {
        const int sid = steps[i].seq;
        std::size_t j = i;
        while (j < steps.size() && steps[j].seq == sid) ++j;
        const Entry& e = entry(sid);
        const int length = backend_.length(e.backend_seq);
        const bool fresh = length == 0 && !started[sid];
        started[sid] = true;
        before[e.backend_seq] = {length, e.rope_delta};
        out.entry_of[e.backend_seq] = sid;
        const auto piece = [&](std::size_t b, std::size_t end, const ImageFeatures* im) {
            VlPlanChunk ch{e.backend_seq, std::span<const int>(ids).subspan(b, end - b), {}};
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
            std::size_t& o = out.own[sid];
            if (o < e.pending.size()) im = e.pending[o++].get();
            else if (fresh && out.shared < queue_.size()) im = queue_[out.shared++].get();
            else
                throw ModelError("forward: sequence " + std::to_string(sid) + ": the image run at its token " +
                                 std::to_string(length + static_cast<int>(k - i)) + " has no image queued (" +
                                 std::to_string(e.pending.size()) + " queued for it)");
            if (k - 1 > text_from) piece(text_from, k - 1, nullptr);
            piece(k - 1, r + 1, im);
            text_from = r + 1;
            k = r + 1;
        }
        if (text_from < j) piece(text_from, j, nullptr);
        i = j;
    }
    out.plan = plan_vl_rows(chunks, before, tok, config_.text.hidden_size);
    return out;
}

void Qwen3VLLm::commit(const Prepared& p) {
    for (const auto& [bseq, st] : p.plan.after) entry(p.entry_of.at(bseq)).rope_delta = st.rope_delta;
    for (const auto& [sid, n] : p.own) {
        auto& q = entry(sid).pending;
        q.erase(q.begin(), q.begin() + static_cast<std::ptrdiff_t>(n));
    }
    queue_.erase(queue_.begin(), queue_.begin() + static_cast<std::ptrdiff_t>(p.shared));
}

std::vector<float> Qwen3VLLm::forward(std::span<const LmStep> steps, std::span<const int> out_rows) {
    if (steps.empty() && out_rows.empty()) return {};  // as Qwen3CpuLm
    const Prepared p = prepare(steps);
    std::vector<float> logits = backend_.forward(p.plan, out_rows);
    commit(p);
    return logits;
}

bool Qwen3VLLm::forward_pick(std::span<const LmStep> steps, std::span<const int> out_rows, const SamplingParams& sp,
                             std::span<const double> uniforms, std::vector<SampledToken>* picked) {
    if (!backend_.picks_on_device()) return false;
    const Prepared p = prepare(steps);
    if (!backend_.forward_pick(p.plan, out_rows, sp, uniforms, picked)) return false;
    commit(p);
    return true;
}

int Qwen3CpuVlBackend::new_sequence() {
    caches_.emplace(next_, text_.new_cache());
    return next_++;
}

KVCache& Qwen3CpuVlBackend::cache(int seq) {
    const auto it = caches_.find(seq);
    if (it == caches_.end()) throw ModelError("no live sequence " + std::to_string(seq));
    return it->second;
}

int Qwen3CpuVlBackend::fork(int seq) {
    KVCache copy = cache(seq);
    caches_.emplace(next_, std::move(copy));
    return next_++;
}

void Qwen3CpuVlBackend::release(int seq) {
    if (caches_.erase(seq) == 0) throw ModelError("no live sequence " + std::to_string(seq));
}

int Qwen3CpuVlBackend::length(int seq) const {
    const auto it = caches_.find(seq);
    if (it == caches_.end()) throw ModelError("no live sequence " + std::to_string(seq));
    return it->second.length();
}

std::vector<float> Qwen3CpuVlBackend::forward(const VlRowPlan& plan, std::span<const int> out_rows) {
    return forward_vl_rows(text_, plan, out_rows, [this](int seq) -> KVCache& { return cache(seq); });
}

}  // namespace cadmate::model
