// Qwen3-VL's language side behind the CausalLm interface, on any text decoder that can run
// planned rows (VlTextBackend: the CPU forward here, the CUDA one in kernels/model), so
// generate() and the rollout loop run unchanged on both devices.
//
// Every image run fed to a sequence (vision_start, image tokens, vision_end, all in one
// forward chunk of that sequence) takes the next image queued for the sequence
// (queue_images(seq, ...): what the rollout's message encoder does before the loop feeds
// the ids), in whichever chunk it comes: a fresh prompt or ids appended to a live sequence
// (a later turn's user message). Text continues at the sequence's next text position
// (previous largest position + 1), an image's grid is offset by the text position before
// it: the positions are get_rope_index's over the whole conversation (vl_row_plan.hpp).
// Image tokens outside such a run (a generated token, one decode step) are text, as in
// transformers' generate. generate() opens its sequences itself: queue_images(images)
// without a sequence is for them (a fresh sequence's first chunk takes the shared queue once
// its own is used up).
#pragma once

#include <deque>
#include <map>
#include <memory>
#include <span>
#include <vector>

#include "model/checkpoint/qwen3vl_config.hpp"
#include "model/qwen3/causal_lm.hpp"
#include "model/qwen3/kv_cache.hpp"
#include "model/vl/qwen3vl_cpu.hpp"
#include "model/vl/vl_row_plan.hpp"

namespace cadmate::model {

// What Qwen3VLLm needs of a text decoder: sequences with KV caches, and one forward over
// planned rows (each sequence's rows take its next slots, in order).
class VlTextBackend {
public:
    virtual ~VlTextBackend() = default;
    virtual const char* device() const = 0;
    virtual int new_sequence() = 0;
    virtual int fork(int seq) = 0;
    virtual void release(int seq) = 0;
    virtual int length(int seq) const = 0;
    // Logits [out_rows.size()][vocab] of the listed plan rows.
    virtual std::vector<float> forward(const VlRowPlan& plan, std::span<const int> out_rows) = 0;
    // As CausalLm::forward_pick (the next token picked where the logits are).
    virtual bool picks_on_device() const { return false; }
    virtual bool forward_pick(const VlRowPlan& /*plan*/, std::span<const int> /*out_rows*/, const SamplingParams& /*p*/,
                              std::span<const double> /*uniforms*/, std::vector<SampledToken>* /*picked*/) {
        return false;
    }
};

// Where a Qwen3-VL CausalLm takes the image features of the next image runs fed to a
// sequence (the message encoder's side of model/generate/message.hpp).
class ImageFeatureQueue {
public:
    virtual ~ImageFeatureQueue() = default;
    // Images for sequence `seq`'s next image runs, in order.
    virtual void queue_images(int seq, std::vector<std::shared_ptr<const ImageFeatures>> images) = 0;
};

class Qwen3VLLm : public CausalLm, public ImageFeatureQueue {
public:
    Qwen3VLLm(const Qwen3VLConfig& config, VlTextBackend& backend) : config_(config), backend_(backend) {}
    const Qwen3Config& config() const override { return config_.text; }
    const Qwen3VLConfig& vl_config() const { return config_; }
    const char* device() const override { return backend_.device(); }
    int new_sequence() override;
    // The copy keeps the rope delta and the images still queued for the parent (the same
    // features, shared, not copied): each of the two consumes them when fed their runs.
    int fork(int seq) override;
    void release(int seq) override;
    int length(int seq) const override;
    int rope_delta(int seq) const;
    void queue_images(int seq, std::vector<std::shared_ptr<const ImageFeatures>> images) override;
    void queue_images(int seq, std::vector<ImageFeatures> images);
    std::size_t queued_images(int seq) const;
    // For generate(): images for the next fresh sequences' prompts, in order.
    void queue_images(std::vector<ImageFeatures> images);
    std::size_t queued_images() const { return queue_.size(); }
    // A chunk's image runs with no image queued for them is a ModelError; nothing is
    // consumed or fed when forward throws.
    std::vector<float> forward(std::span<const LmStep> steps, std::span<const int> out_rows) override;
    bool picks_on_device() const override { return backend_.picks_on_device(); }
    bool forward_pick(std::span<const LmStep> steps, std::span<const int> out_rows, const SamplingParams& p,
                      std::span<const double> uniforms, std::vector<SampledToken>* picked) override;

private:
    struct Entry {
        int backend_seq = 0;
        int rope_delta = 0;
        std::deque<std::shared_ptr<const ImageFeatures>> pending;
    };
    // The steps as planned rows, and what running them consumes from the queues.
    struct Prepared {
        VlRowPlan plan;
        std::map<int, std::size_t> own;  // images each sequence's queue gives
        std::size_t shared = 0;          // images the shared queue gives
        std::map<int, int> entry_of;     // backend sequence -> our sequence
    };
    Prepared prepare(std::span<const LmStep> steps) const;
    void commit(const Prepared& p);  // rope deltas, consumed images
    Entry& entry(int id);
    const Entry& entry(int id) const;
    Qwen3VLConfig config_;
    VlTextBackend& backend_;
    std::map<int, Entry> seqs_;
    std::deque<std::shared_ptr<const ImageFeatures>> queue_;  // fresh prompts (generate)
    int next_ = 0;
};

// The CPU text decoder as a VlTextBackend: one KVCache per sequence.
class Qwen3CpuVlBackend final : public VlTextBackend {
public:
    explicit Qwen3CpuVlBackend(const Qwen3Cpu& text) : text_(text) {}
    const char* device() const override { return "cpu"; }
    int new_sequence() override;
    int fork(int seq) override;
    void release(int seq) override;
    int length(int seq) const override;
    std::vector<float> forward(const VlRowPlan& plan, std::span<const int> out_rows) override;

private:
    KVCache& cache(int seq);
    const Qwen3Cpu& text_;
    std::map<int, KVCache> caches_;
    int next_ = 0;
};

// Qwen3VLCpu behind the CausalLm interface (the backend lives in a base constructed first,
// so it exists when Qwen3VLLm takes it).
struct Qwen3CpuVlBackendHolder {
    explicit Qwen3CpuVlBackendHolder(const Qwen3Cpu& text) : backend(text) {}
    Qwen3CpuVlBackend backend;
};
class Qwen3VLCpuLm final : private Qwen3CpuVlBackendHolder, public Qwen3VLLm {
public:
    explicit Qwen3VLCpuLm(const Qwen3VLCpu& model)
        : Qwen3CpuVlBackendHolder(model.text()), Qwen3VLLm(model.config(), backend), model_(model) {}
    const Qwen3VLCpu& model() const { return model_; }

private:
    const Qwen3VLCpu& model_;
};

}  // namespace cadmate::model
