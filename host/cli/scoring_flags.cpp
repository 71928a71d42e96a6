#include "cli/scoring_flags.hpp"

#include <spdlog/spdlog.h>

namespace cadmate::cli {

void add_scoring_flags(CLI::App& app, ScoringFlags& f) {
    app.add_option("--eps", f.eps, "Collision tolerance eps")->capture_default_str()->check(CLI::PositiveNumber);
    app.add_option("--step", f.step, "Sweep step (default: eps)")->check(CLI::PositiveNumber);
    app.add_option("--collisions", f.collisions, "on|off")->check(CLI::IsMember({"on", "off"}))->capture_default_str();
    app.add_option("--collide-with", f.collide_with, "placed|all")
        ->check(CLI::IsMember({"placed", "all"}))
        ->capture_default_str();
    app.add_option("--sweep", f.sweep, "skip (conservative advancement) | dense (every pose)")
        ->check(CLI::IsMember({"skip", "dense"}))
        ->capture_default_str();
    app.add_option("--move-reuse", f.move_reuse,
                   "on: a move identical to one already swept in the batch takes its result (same results); off: "
                   "every move swept")
        ->check(CLI::IsMember({"on", "off"}))
        ->capture_default_str();
    app.add_option("--device", f.device, "cpu|cuda|auto")->check(CLI::IsMember({"cpu", "cuda", "auto"}))->capture_default_str();
    app.add_option("--threads", f.threads, "Worker threads (0 = all cores)")->check(CLI::NonNegativeNumber);
    add_reward_flags(app, f.reward);
}

Scoring make_scoring(const ScoringFlags& f) {
    Scoring s;
    s.device = select_device(f.device);  // its errors name the flag
    // The GPU runs the sweeps (the work); parsing, execution and rewards stay on the CPU.
    spdlog::info("device: {} ({} requested){}", s.device.detail, f.device,
                 s.device.device == Device::Cuda ? ": collision sweeps on the GPU" : "");
    BatchOptions& opt = s.options;
    opt.config = f.reward.resolve();
    opt.threads = f.threads;
    opt.collisions.on = f.collisions == "on";
    opt.collisions.eps = f.eps;
    opt.collisions.step = f.step > 0 ? f.step : f.eps;
    opt.collisions.collide_with = f.collide_with;
    if (opt.collisions.on) {
        SweepOptions so;
        so.eps = opt.collisions.eps;
        so.step = opt.collisions.step;
        so.dense = f.sweep == "dense";
        so.collide_with_all = f.collide_with == "all";
        so.reuse_identical_moves = f.move_reuse == "on";
        const bool on_gpu = s.device.device == Device::Cuda;
        if (on_gpu && so.dense) spdlog::warn("--sweep dense: the GPU engine always proves its skipped poses (same results)");
        opt.batch_sweep = make_batch_sweep_function(on_gpu, *s.cache, so, s.totals.get());
        spdlog::info("collisions on: eps {}, step {}, collide with {}, {} sweep, move reuse {}", so.eps, so.step,
                     f.collide_with, f.sweep, f.move_reuse);
    } else {
        spdlog::warn("collisions off: collision_free counts executed turns only; the output says \"collisions\": \"off\"");
    }
    return s;
}

}  // namespace cadmate::cli
