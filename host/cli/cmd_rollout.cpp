// `cadmate rollout --model DIR --dataset D --samples K --out rollouts.jsonl`: K multi-turn
// cot conversations per assembly (Fig. 11) with a Qwen3 or Qwen3-VL checkpoint, the engine
// executing every turn's selection and giving the model the new state (host/rollout/):
// as poses (text mode) or, with Qwen3-VL, as rendered views (vision mode, its default).
// Writes SPEC 9 lines that `cadmate reward` scores unchanged; --score also scores them here
// with the reward engine (the same code and flags as `cadmate reward`). docs/rollout.md.
#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include <chrono>
#include <fstream>
#include <optional>
#include <set>
#include <sstream>

#include "cli/commands.hpp"
#include "cli/lm_device.hpp"
#include "cli/scoring_flags.hpp"
#include "data/dataset_io.hpp"
#include "model/checkpoint/read_text.hpp"
#include "model/common/model_error.hpp"
#include "model/generate/message.hpp"
#include "model/vision/vision_weights.hpp"
#include "model/vl/qwen3vl_lm.hpp"
#include "model/vl/vl_message_encoder.hpp"
#if CADMATE_HAVE_CUDA
#include "kernels/vision/vision_gpu.hpp"
#endif
#include "report/rewards_writer.hpp"
#include "rollout/rendered_views.hpp"
#include "rollout/rollout_line.hpp"
#include "rollout/rollout_loop.hpp"
#include "score/batch.hpp"

namespace cadmate::cli {
namespace {

struct RolloutArgs {
    std::string model, tokenizer, dataset, out, rewards_out, dtype = "auto", mode = "text";
    std::vector<std::string> assemblies, stop;
    int samples = 8, max_turns = 0, max_new = 1024, top_k = 0, batch = 0, size = 448;
    float temperature = 0.95f, top_p = 0.9f;
    std::uint64_t seed = 0;
    bool greedy = false, think = false, score = false, input_ids = false;
    std::optional<std::uint64_t> random_weights;  // --random-weights SEED (CUDA speed runs)
    ScoringFlags scoring;  // its --device is also the model's
};

// The flags that only mean something with --score.
const std::vector<std::string> kScoreOnly = {"--eps", "--step", "--collisions", "--collide-with", "--sweep",
                                             "--threads", "--config", "--w-spatial", "--w-collision", "--w-format",
                                             "--tau-t", "--tau-r", "--rotation", "--std", "--rewards-out"};

// Qwen3-VL checkpoints name their architecture (or model_type) in config.json.
bool is_vl_checkpoint(const std::string& dir, std::string& arch) {
    const nlohmann::json c = nlohmann::json::parse(model::read_text_file(dir + "/config.json"), nullptr, false);
    if (c.is_discarded()) throw model::ModelError(dir + "/config.json: malformed JSON");
    arch = c.contains("architectures") && c["architectures"].is_array() && !c["architectures"].empty() &&
                   c["architectures"][0].is_string()
               ? c["architectures"][0].get<std::string>()
               : c.value("model_type", std::string("unknown"));
    const std::string type = c.contains("model_type") && c["model_type"].is_string() ? c["model_type"].get<std::string>() : "";
    return arch.find("VL") != std::string::npos || type.find("_vl") != std::string::npos;
}

// Usage errors (exit 2) found before anything is loaded; empty when the flags are fine.
std::string usage_error(const RolloutArgs& a, const CLI::App& app) {
    if (a.max_new < 1) return "--max-new must be >= 1";
    if (a.max_turns < 0) return "--max-turns must be >= 0 (0: movable parts + 2)";
    if (!a.greedy && !(a.temperature > 0)) return "--temperature must be > 0 (or --greedy)";
    if (!(a.top_p > 0 && a.top_p <= 1)) return "--top-p must be in (0, 1]";
    if (a.top_k < 0) return "--top-k must be >= 0";
    if (a.batch < 0) return "--batch must be >= 0 (0: every assembly at once)";
    if (a.random_weights && a.scoring.device == "cpu") return "--random-weights needs --device cuda (or auto with a GPU)";
    if (!a.score)
        for (const auto& f : kScoreOnly)
            if (app.count(f) > 0) return f + " needs --score";
    return "";
}

std::string rewards_path(const RolloutArgs& a) {
    if (!a.rewards_out.empty()) return a.rewards_out;
    const std::string ext = ".jsonl";
    const bool has_ext = a.out.size() > ext.size() && a.out.compare(a.out.size() - ext.size(), ext.size(), ext) == 0;
    return (has_ext ? a.out.substr(0, a.out.size() - ext.size()) : a.out) + ".rewards.jsonl";
}

// Scores the lines with the reward engine exactly as `cadmate reward --rollouts OUT` would.
int score_lines(const RolloutArgs& a, const Dataset& ds, const std::string& lines) {
    Scoring scoring = make_scoring(a.scoring);
    std::istringstream in(lines);
    const std::vector<RolloutRecord> records = read_rollouts(in, a.out);
    const auto results = score_batch(ds, records, scoring.options);
    const std::string path = rewards_path(a);
    std::ofstream out(path, std::ios::binary);
    if (!out) {
        spdlog::error("{}: cannot open for writing", path);
        return kExitFailure;
    }
    write_rewards(out, records, results, scoring.options.collisions);
    out.flush();
    if (!out) {
        spdlog::error("{}: write failed", path);
        return kExitFailure;
    }
    const BatchSummary s = summarize(results);
    spdlog::info("score: {} rollouts ({} bad) | mean reward {:.4f} | pass rate {:.1f}% | format rate {:.3f} | "
                 "collisions {} -> {}",
                 s.rollouts, s.bad, s.mean_reward, 100.0 * s.pass_rate, s.format_rate,
                 scoring.options.collisions.on ? "on" : "off", path);
    return kExitOk;
}

// The model the loop runs and the encoder of its inputs: a Qwen3 checkpoint on the device
// --device picks (text only), or a Qwen3-VL one whose language side and (in vision mode,
// with preprocessor_config.json) vision encoder run there too.
struct RolloutModel {
    LoadedLm text;
    LoadedVlLm vl;
    std::unique_ptr<model::VisionEncoder> vision;
    std::unique_ptr<model::MessageEncoder> encoder;
    model::CausalLm* lm = nullptr;
    std::string detail;
};

RolloutModel load_model(const RolloutArgs& a, bool vl, const model::BpeTokenizer& tok, const std::string& tok_path) {
    RolloutModel m;
    if (!vl) {
        m.text = load_lm(a.model, a.scoring.device, a.dtype, a.random_weights);
        m.lm = m.text.lm.get();
        m.detail = m.text.detail;
        m.encoder = std::make_unique<model::TextEncoder>(tok);
        return m;
    }
    m.vl = load_vl_lm(a.model, a.scoring.device, a.dtype, a.random_weights);
    m.lm = m.vl.lm.get();
    m.detail = m.vl.detail;
    if (a.mode != "vision") {
        m.encoder = std::make_unique<model::TextEncoder>(tok);  // text positions only
        return m;
    }
    const model::Qwen3VLConfig& c = m.vl.config;
#if CADMATE_HAVE_CUDA
    // The vision encoder on the same GPU, in the decoder's precision (random weights too, from
    // the seed's own stream: the decoder's tensors are numbered from seed * 1000003).
    const gpu::LmType vt = m.vl.fp32 ? gpu::LmType::f32 : gpu::LmType::bf16;
    if (m.vl.cuda && a.random_weights) m.vision = gpu::Qwen3VLVisionGpu::random(c.vision, vt, *a.random_weights ^ 0x5649534fu);
#endif
    if (!m.vision) {
        model::Qwen3VLVisionWeights vw = model::load_vision_weights(model::Checkpoint(a.model, c.text), c.vision);
#if CADMATE_HAVE_CUDA
        if (m.vl.cuda) m.vision = std::make_unique<gpu::Qwen3VLVisionGpu>(vw, vt);
#endif
        if (!m.vision) m.vision = std::make_unique<model::Qwen3VLVisionCpu>(std::move(vw));
    }
    const model::ImageProcessorConfig pre =
        model::load_image_processor_config(a.model + "/preprocessor_config.json");
    m.encoder = std::make_unique<model::Qwen3VLMessageEncoder>(tok, c, *m.vision, pre, *m.vl.lm, tok_path);
    return m;
}

// Vision mode's image side: a multiple of 32 (the renderer, and the Qwen3-VL patch grid of
// 16-pixel patches merged 2 x 2) and of the checkpoint's own patch * merge, so the
// preprocessor never resizes a view. Empty when fine.
std::string size_error(const RolloutArgs& a) {
    if (a.size < 32 || a.size % 32 != 0 || a.size > 4096) return "--size must be a multiple of 32 in [32, 4096]";
    const model::Qwen3VLConfig c = model::load_qwen3vl_config(a.model + "/config.json");
    const int factor = c.vision.patch_size * c.vision.spatial_merge_size;
    if (factor > 0 && a.size % factor != 0)
        return "--size must be a multiple of the checkpoint's patch_size * spatial_merge_size (" + std::to_string(factor) + ")";
    return "";
}

int run_rollout(const RolloutArgs& given, const CLI::App& app) {
    if (const std::string e = usage_error(given, app); !e.empty()) {
        spdlog::error("{}", e);
        return kExitUsage;
    }
    RolloutArgs a = given;
    std::string arch;
    const bool vl = is_vl_checkpoint(a.model, arch);
    if (app.count("--mode") == 0 && vl) {
#if CADMATE_HAVE_RENDER
        a.mode = "vision";  // a Qwen3-VL checkpoint sees the states as images
#else
        spdlog::warn("rollout: {} is {}, but this build has no renderer: text mode", a.model, arch);
#endif
    }
    if (a.mode == "vision") {
#if !CADMATE_HAVE_RENDER
        spdlog::error("--mode vision: this build has no renderer (-DCADMATE_RENDER=OFF)");
        return kExitUsage;
#endif
        if (!vl) {
            spdlog::error("--mode vision needs a Qwen3-VL checkpoint; {} is {}", a.model, arch);
            return kExitUsage;
        }
        if (const std::string e = size_error(a); !e.empty()) {
            spdlog::error("{}", e);
            return kExitUsage;
        }
    }
    std::unique_ptr<rollout::StateViews> views;  // vision mode: the images of every state
#if CADMATE_HAVE_RENDER
    if (a.mode == "vision") {
        RenderOptions vo;
        vo.size = a.size;
        views = std::make_unique<rollout::RenderedViews>(vo);
    }
#endif

    LoadOptions lo;
    lo.load_meshes = a.mode == "vision" || (a.score && a.scoring.collisions == "on");
    const Dataset ds = load_dataset(a.dataset, lo);
    for (const auto& w : ds.warnings) spdlog::warn("{}", w);
    std::vector<const Assembly*> chosen;
    if (a.assemblies.empty()) {
        for (const auto& [id, err] : ds.failed) spdlog::warn("rollout: skipping {}: {}", id, err);
        for (const Assembly& x : ds.assemblies) chosen.push_back(&x);
    } else {
        std::set<std::string> seen;
        for (const std::string& id : a.assemblies) {
            if (!seen.insert(id).second) continue;
            if (const Assembly* x = ds.find(id)) {
                chosen.push_back(x);
            } else if (const auto f = ds.failed.find(id); f != ds.failed.end()) {
                spdlog::error("--assemblies: {} failed to load: {}", id, f->second);
                return kExitFailure;
            } else {
                spdlog::error("--assemblies: {} is not in {} ({} assemblies there)", id, a.dataset, ds.assemblies.size());
                return kExitUsage;
            }
        }
    }

    const auto t_load = std::chrono::steady_clock::now();
    const std::string tok_path = a.tokenizer.empty() ? a.model + "/tokenizer.json" : a.tokenizer;
    const auto tok = model::BpeTokenizer::from_file(tok_path);
    RolloutModel loaded = load_model(a, vl, tok, tok_path);
    spdlog::info("rollout: model loaded in {:.1f} s (device {}), {} assemblies x {} samples, {} mode",
                 std::chrono::duration<double>(std::chrono::steady_clock::now() - t_load).count(), loaded.detail,
                 chosen.size(), a.samples, a.mode);
    std::ofstream out(a.out, std::ios::binary);
    if (!out) throw model::ModelError(a.out + ": cannot write");

    rollout::RolloutOptions ro;
    ro.samples = a.samples;
    ro.max_turns = a.max_turns;
    ro.seed = a.seed;
    ro.think = a.think;
    ro.views = views.get();
    ro.generate.max_new = a.max_new;
    ro.generate.sampling = {a.greedy, a.greedy ? 1.0f : a.temperature, a.top_p, a.top_k};
    ro.generate.stop_ids = loaded.lm->config().eos_token_ids;
    if (const auto id = tok.token_id("<|endoftext|>")) ro.generate.stop_ids.push_back(*id);
    ro.generate.stop_strings = a.stop;

    const size_t per_batch = a.batch > 0 ? size_t(a.batch) : std::max<size_t>(chosen.size(), 1);
    const size_t batches = (chosen.size() + per_batch - 1) / per_batch;
    rollout::RolloutStats total;
    std::string lines;
    for (size_t b = 0; b < batches; ++b) {
        const std::vector<const Assembly*> part(chosen.begin() + std::ptrdiff_t(b * per_batch),
                                                chosen.begin() + std::ptrdiff_t(std::min(chosen.size(), (b + 1) * per_batch)));
        ro.progress = [&](const rollout::TurnProgress& p) {
            spdlog::info("rollout: batch {}/{} turn {}: {}/{} conversations, {} input + {} new tokens, {:.1f} s "
                         "({:.1f} new tokens/s)",
                         b + 1, batches, p.turn, p.active, p.conversations, p.input_tokens, p.new_tokens, p.seconds,
                         p.seconds > 0 ? double(p.new_tokens) / p.seconds : 0.0);
        };
        rollout::RolloutStats st;
        const auto convs = rollout::run_rollouts(*loaded.lm, *loaded.encoder, tok, part, ro, &st);
        for (const auto& c : convs) {
            const std::string l = rollout::rollout_line(c, a.input_ids).dump() + "\n";
            out << l;
            lines += l;
        }
        total.conversations += st.conversations;
        total.turns += st.turns;
        total.new_tokens += st.new_tokens;
        total.input_tokens += st.input_tokens;
        total.seconds += st.seconds;
        total.model_s += st.model_s;
        total.inputs_s += st.inputs_s;
        total.encode_s += st.encode_s;
        total.engine_s += st.engine_s;
        // Running totals after every batch: a run stopped by a timeout still tells where its
        // time went.
        spdlog::info("rollout: after batch {}/{}: {} conversations, {} turns, {} new tokens in {:.1f} s; time split so "
                     "far: model {:.2f} s, inputs {:.2f} s, encoding {:.2f} s, engine {:.2f} s",
                     b + 1, batches, total.conversations, total.turns, total.new_tokens, total.seconds, total.model_s,
                     total.inputs_s, total.encode_s, total.engine_s);
    }
    out.flush();
    if (!out) throw model::ModelError(a.out + ": write failed");
    const double s = total.seconds;
    spdlog::info("rollout: {} conversations, {} turns, {} new tokens ({} input) in {:.1f} s: {:.2f} turns/s, "
                 "{:.1f} tokens/s ({}) -> {}",
                 total.conversations, total.turns, total.new_tokens, total.input_tokens, s, s > 0 ? total.turns / s : 0.0,
                 s > 0 ? total.new_tokens / s : 0.0, loaded.detail, a.out);
    spdlog::info("rollout: time split: model {:.2f} s, inputs (rendering + prompt text) {:.2f} s, encoding "
                 "(tokenizer + vision encoder) {:.2f} s, engine (parse + execute) {:.2f} s",
                 total.model_s, total.inputs_s, total.encode_s, total.engine_s);
    if (!a.score) return kExitOk;
    const auto t_score = std::chrono::steady_clock::now();
    const int rc = score_lines(a, ds, lines);
    spdlog::info("rollout: scoring (parse + execute + sweeps when collisions are on) {:.2f} s",
                 std::chrono::duration<double>(std::chrono::steady_clock::now() - t_score).count());
    return rc;
}

}  // namespace

Runner add_rollout(CLI::App& app) {
    auto a = std::make_shared<RolloutArgs>();
    app.add_option("--model", a->model, "Hugging Face checkpoint directory (Qwen3ForCausalLM or Qwen3VLForConditionalGeneration)")->required();
    app.add_option("--dataset", a->dataset, "dataset root (SPEC 2)")->required();
    app.add_option("--out", a->out, "rollouts JSONL to write (SPEC 9, mode cot)")->required();
    app.add_option("--tokenizer", a->tokenizer, "tokenizer.json (default: DIR/tokenizer.json)");
    app.add_option("--samples", a->samples, "conversations per assembly (one GRPO group)")
        ->capture_default_str()->check(CLI::PositiveNumber);
    app.add_option("--max-turns", a->max_turns, "turns per conversation (0: movable parts + 2)")->capture_default_str();
    app.add_option("--max-new", a->max_new, "max new tokens per turn")->capture_default_str();
    app.add_option("--temperature", a->temperature, "sampling temperature")->capture_default_str();
    app.add_option("--top-p", a->top_p, "nucleus mass")->capture_default_str();
    app.add_option("--top-k", a->top_k, "top-k (0: off)")->capture_default_str();
    app.add_flag("--greedy", a->greedy, "argmax decoding instead of sampling");
    app.add_option("--seed", a->seed, "seed; a conversation's stream is (seed, assembly id, sample)")->capture_default_str();
    app.add_option("--dtype", a->dtype, "CUDA weights: auto|fp32|bf16")->capture_default_str()
        ->check(CLI::IsMember({"auto", "fp32", "bf16"}));
    app.add_option("--random-weights", a->random_weights,
                   "CUDA speed runs: random weights of config.json's shape from this seed (no weight files read)");
    app.add_option("--mode", a->mode,
                   "text: states as poses | vision: states as images (Qwen3-VL; its default with a Qwen3-VL checkpoint)")
        ->check(CLI::IsMember({"text", "vision"}));
    app.add_option("--size", a->size, "vision: image side in pixels (a multiple of 32)")->capture_default_str();
    app.add_option("--assemblies", a->assemblies, "only these assembly ids (comma-separated)")->delimiter(',');
    app.add_option("--batch", a->batch, "assemblies whose conversations run together (0: all)")->capture_default_str();
    app.add_option("--stop", a->stop, "also end a turn once its text contains this string (repeatable)");
    app.add_flag("--think", a->think, "leave Qwen3 thinking on (default: the empty think block of enable_thinking=False)");
    app.add_flag("--input-ids", a->input_ids, "also write input_ids: the tokens fed before each turn");
    app.add_flag("--score", a->score, "score the rollouts with the reward engine too (flags as `cadmate reward`)");
    app.add_option("--rewards-out", a->rewards_out, "rewards JSONL of --score (default: OUT without .jsonl + .rewards.jsonl)");
    add_scoring_flags(app, a->scoring);
    return [a, &app]() { return run_rollout(*a, app); };
}

}  // namespace cadmate::cli
