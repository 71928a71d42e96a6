// Subcommands of the `cadmate` binary (SPEC 11). Each registers its options on `app` and
// returns the function that runs it (returning the process exit status).
#pragma once

#include <CLI/CLI.hpp>
#include <functional>

namespace cadmate::cli {

using Runner = std::function<int()>;

// Exit statuses of SPEC 11.
constexpr int kExitOk = 0;
constexpr int kExitFailure = 1;
constexpr int kExitUsage = 2;

Runner add_reward(CLI::App& app);
Runner add_synth(CLI::App& app);
Runner add_filter(CLI::App& app);
Runner add_validate(CLI::App& app);
#if CADMATE_HAVE_RENDER  // left out of the device machine's build (-DCADMATE_RENDER=OFF)
Runner add_render(CLI::App& app);
Runner add_report(CLI::App& app);
#endif
Runner add_eval(CLI::App& app);
Runner add_tokenize(CLI::App& app);
Runner add_lm(CLI::App& app);
Runner add_generate(CLI::App& app);
Runner add_rollout(CLI::App& app);
Runner add_import(CLI::App& app);
Runner add_plan(CLI::App& app);
Runner add_serve(CLI::App& app);
Runner add_bench(CLI::App& app);

}  // namespace cadmate::cli
