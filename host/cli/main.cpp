// `cadmate`: one binary, one subcommand per job (SPEC 11). Logs go to stderr through
// spdlog; results go to files or stdout.
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <exception>
#include <map>

#include "cli/commands.hpp"

int main(int argc, char** argv) {
    auto logger = spdlog::stderr_color_mt("cadmate");
    spdlog::set_default_logger(logger);
    spdlog::set_pattern("[%H:%M:%S.%e] [%^%l%$] %v");

    CLI::App app{"cadmate: batch rollout engine for RL of CAD assembly models"};
    app.set_version_flag("--version", std::string(CADMATE_VERSION));
    app.require_subcommand(1);
    std::string log_level = "info";
    app.add_option("--log-level", log_level, "trace|debug|info|warn|error|off")->capture_default_str();

    std::map<const CLI::App*, cadmate::cli::Runner> runners;
    auto reg = [&](auto add, const char* name, const char* help) {
        CLI::App* sub = app.add_subcommand(name, help);
        runners[sub] = add(*sub);
    };
    reg(cadmate::cli::add_reward, "reward", "Score rollouts (SPEC 9); no inputs = the embedded default");
    reg(cadmate::cli::add_synth, "synth", "Write a procedural synthetic dataset");
    reg(cadmate::cli::add_filter, "filter", "pass@k data filter over a rewards JSONL");
    reg(cadmate::cli::add_validate, "validate", "Load a dataset, print its errors and warnings");
#if CADMATE_HAVE_RENDER
    reg(cadmate::cli::add_render, "render", "Render an assembly and a rollout headless (SPEC 8): reference, views, parts, animation");
    reg(cadmate::cli::add_report, "report", "Static HTML report of a rewards JSONL, with images");
#endif
    reg(cadmate::cli::add_eval, "eval", "Evaluation metrics of SPEC 7 (CD, PA, MMD) for rollouts or poses");
    reg(cadmate::cli::add_tokenize, "tokenize", "Token ids of a text under a tokenizer.json, as a JSON array");
    reg(cadmate::cli::add_lm, "lm", "Run a Qwen3 checkpoint on one prompt (CPU or CUDA): generated ids and text as JSON");
    reg(cadmate::cli::add_serve, "serve", "Reward server for RL trainers: POST /get_reward (OpenRLHF and extended shapes), /health, /metrics");
    reg(cadmate::cli::add_import, "import", "Meshes of one assembly in world coordinates -> a normalised dataset with checks");
    reg(cadmate::cli::add_plan, "plan", "Assembly-by-disassembly planning: order, trajectories, A.2 initial poses");
    reg(cadmate::cli::add_generate, "generate", "Sample K rollouts per assembly with a Qwen3 checkpoint (Fig. 13 prompt) into a rollouts JSONL");
    reg(cadmate::cli::add_rollout, "rollout", "Multi-turn cot rollouts (Fig. 11): the engine executes every turn and shows the model the new state");
    reg(cadmate::cli::add_bench, "bench", "Benchmark a workload (reward, sweep, chamfer, eval): median of repeats as JSON");

    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        const int code = app.exit(e);
        // --help / --version exit 0; every other parse error is a usage error (SPEC 11).
        return code == 0 ? 0 : cadmate::cli::kExitUsage;
    }
    spdlog::set_level(spdlog::level::from_str(log_level));
    try {
        for (auto& [sub, run] : runners)
            if (sub->parsed()) return run();
    } catch (const std::exception& e) {
        spdlog::error("{}", e.what());
        return cadmate::cli::kExitFailure;
    }
    return cadmate::cli::kExitUsage;
}
