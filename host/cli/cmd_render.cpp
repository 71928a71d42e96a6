// `cadmate render`: the images of SPEC 8 for one assembly and optionally one rollout: the
// reference view (with its A.1 score), the initial state and every turn from the standard
// views, each part alone, and the sweep animation with collisions in red.
#include <spdlog/spdlog.h>

#include <chrono>
#include <filesystem>
#include <memory>

#include "cli/commands.hpp"
#include "data/dataset_io.hpp"
#include "render/render_job.hpp"

namespace cadmate::cli {
namespace {

struct RenderArgs {
    std::string dataset, assembly, rollouts, out;
    long long rollout = -1;        // the record's "rollout" field
    long long rollout_index = -1;  // position among the file's records for this assembly
    std::string hidden_edges = "auto";
    std::string framing = "spec";
    std::string collisions = "on";
    std::string collide_with = "placed";
    bool no_ffmpeg = false;
    RenderJobOptions job;
};

// The dataset's assembly `id` with its meshes (only that one is loaded with meshes).
bool load_one(const std::string& root, const std::string& id, Assembly& out) {
    LoadOptions lo;
    lo.load_meshes = false;
    const Dataset d = load_dataset(root, lo);
    const Assembly* a = d.find(id);
    if (!a) {
        auto f = d.failed.find(id);
        if (f != d.failed.end())
            spdlog::error("assembly {} in {} failed to load: {}", id, root, f->second);
        else
            spdlog::error("assembly {} is not in {} ({} assemblies there)", id, root, d.assemblies.size());
        return false;
    }
    std::vector<std::string> warnings;
    out = load_assembly(a->dir, warnings);
    for (const auto& w : warnings) spdlog::warn("{}", w);
    return true;
}

int run_render(RenderArgs& args) {
    if (args.rollouts.empty() && (args.rollout >= 0 || args.rollout_index >= 0)) {
        spdlog::error("--rollout/--rollout-index need --rollouts");
        return kExitUsage;
    }
    if (args.rollout >= 0 && args.rollout_index >= 0) {
        spdlog::error("give --rollout or --rollout-index, not both");
        return kExitUsage;
    }
    Assembly a;
    if (!load_one(args.dataset, args.assembly, a)) return kExitFailure;

    std::vector<RolloutRecord> records;
    const RolloutRecord* chosen = nullptr;
    if (!args.rollouts.empty()) {
        records = read_rollouts_file(args.rollouts);
        std::vector<const RolloutRecord*> mine;
        for (const auto& r : records)
            if (r.assembly == a.id) mine.push_back(&r);
        if (mine.empty()) {
            spdlog::error("{}: no rollout names assembly {}", args.rollouts, a.id);
            return kExitFailure;
        }
        if (args.rollout >= 0) {
            for (const auto* r : mine)
                if (r->rollout == args.rollout && !chosen) chosen = r;
            if (!chosen) {
                spdlog::error("{}: assembly {} has no rollout {}", args.rollouts, a.id, args.rollout);
                return kExitFailure;
            }
        } else {
            const size_t i = args.rollout_index < 0 ? 0 : size_t(args.rollout_index);
            if (i >= mine.size()) {
                spdlog::error("{}: --rollout-index {} but assembly {} has {} rollouts there", args.rollouts, i, a.id,
                              mine.size());
                return kExitFailure;
            }
            chosen = mine[i];
        }
        if (!chosen->error.empty()) {
            spdlog::error("{}: line {}: {}", args.rollouts, chosen->line, chosen->error);
            return kExitFailure;
        }
        spdlog::info("rollout: {} line {} (group {}, rollout {})", args.rollouts, chosen->line, chosen->group,
                     chosen->rollout);
    }

    RenderJobOptions& opt = args.job;
    opt.reference_hidden_edges = args.hidden_edges != "off";
    opt.state_hidden_edges = args.hidden_edges == "on";
    opt.fit = args.framing == "fit";
    opt.collisions = args.collisions == "on";
    opt.collide_with_all = args.collide_with == "all";
    opt.ffmpeg = !args.no_ffmpeg;
    if (opt.step <= 0) opt.step = opt.eps;

    const auto t0 = std::chrono::steady_clock::now();
    const auto m = render_assembly(a, chosen, args.out, opt);
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    size_t images = 2 + m["initial"].size() + m["parts"].size();
    for (const auto& t : m.value("turns", nlohmann::ordered_json::array())) images += t["images"].size();
    std::string anim = "no animation";
    if (m.contains("animation")) {
        const auto& an = m["animation"];
        anim = fmt::format("animation: {} frames ({}) at {}, {} contact(s)", an["frames"].get<size_t>(),
                           an["format"].get<std::string>(), an["path"].get<std::string>(), an["contacts"].size());
    }
    spdlog::info("{}: {} images, {}, in {:.2f} s; reference view azimuth {:.0f} deg ({} hemisphere), score {:.4f}",
                 args.out, images, anim, secs, m["reference"]["azimuth_deg"].get<double>(),
                 m["reference"]["hemisphere"].get<std::string>(), m["reference"]["score"].get<double>());
    return kExitOk;
}

}  // namespace

Runner add_render(CLI::App& app) {
    auto args = std::make_shared<RenderArgs>();
    args->job.step = -1;
    app.add_option("--dataset", args->dataset, "Dataset folder (SPEC 2)")->required();
    app.add_option("--assembly", args->assembly, "Assembly id")->required();
    app.add_option("--out", args->out, "Output folder (created)")->required();
    app.add_option("--rollouts", args->rollouts, "Rollouts JSONL (SPEC 9); without it, the ground-truth rollout");
    app.add_option("--rollout", args->rollout, "Render the rollout of this assembly whose \"rollout\" field is K")
        ->check(CLI::NonNegativeNumber);
    app.add_option("--rollout-index", args->rollout_index,
                   "Render the i-th (0-based) rollout of this assembly in the file (default 0)")
        ->check(CLI::NonNegativeNumber);
    app.add_option("--size", args->job.view.size, "Image width and height in pixels")
        ->capture_default_str()
        ->check(CLI::Range(16, 4096));
    app.add_option("--supersample", args->job.view.supersample, "Anti-aliasing: render this many times larger")
        ->capture_default_str()
        ->check(CLI::Range(1, 8));
    app.add_option("--every", args->job.every, "One animation frame per this many checked sweep poses (0: no animation)")
        ->capture_default_str();
    app.add_option("--max-frames", args->job.max_frames, "At most this many animation frames (--every is raised)")
        ->capture_default_str()
        ->check(CLI::PositiveNumber);
    app.add_option("--step", args->job.step, "Sweep step of the animation and contact check (default: eps)")
        ->check(CLI::PositiveNumber);
    app.add_option("--eps", args->job.eps, "Collision tolerance eps (SPEC 5)")->capture_default_str()->check(CLI::PositiveNumber);
    app.add_option("--collisions", args->collisions, "on: sweep for contacts and paint them red | off")
        ->check(CLI::IsMember({"on", "off"}))
        ->capture_default_str();
    app.add_option("--collide-with", args->collide_with, "placed|all (SPEC 4)")
        ->check(CLI::IsMember({"placed", "all"}))
        ->capture_default_str();
    app.add_option("--hidden-edges", args->hidden_edges, "auto: on in the reference image only | on | off")
        ->check(CLI::IsMember({"auto", "on", "off"}))
        ->capture_default_str();
    app.add_option("--framing", args->framing,
                   "spec: SPEC 8's standard cameras | fit: same directions, backed off until every part is in frame")
        ->check(CLI::IsMember({"spec", "fit"}))
        ->capture_default_str();
    app.add_option("--fps", args->job.fps, "MP4 frame rate")->capture_default_str()->check(CLI::Range(1, 120));
    app.add_flag("--no-ffmpeg", args->no_ffmpeg, "Numbered PNG frames even when ffmpeg is installed");
    app.add_option("--samples", args->job.reference.samples_per_part, "Reference view: surface samples per part")
        ->capture_default_str()
        ->check(CLI::Range(8, 100000));
    return [args] { return run_render(*args); };
}

}  // namespace cadmate::cli
