// `cadmate filter --rewards R.jsonl [--rollouts X.jsonl] [--out F.jsonl]`: the pass@k filter.
// Without --rollouts it writes one line per kept group; with it, the rollout lines of the
// kept groups (ready for RL training).
#include <spdlog/spdlog.h>

#include <fstream>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <unordered_set>

#include "cli/commands.hpp"
#include "score/passk_filter.hpp"

namespace cadmate::cli {
namespace {

struct FilterArgs {
    std::string rewards, rollouts, out;
};

int run_filter(const FilterArgs& args) {
    std::ifstream in(args.rewards, std::ios::binary);
    if (!in) {
        spdlog::error("{}: cannot open", args.rewards);
        return kExitFailure;
    }
    std::vector<std::string> errors;
    const auto groups = tally_passk(in, errors);
    for (const auto& e : errors) spdlog::warn("{}: {}", args.rewards, e);

    std::unique_ptr<std::ofstream> file;
    if (!args.out.empty()) file = std::make_unique<std::ofstream>(args.out, std::ios::binary);
    std::ostream& out = file ? *file : std::cout;
    size_t kept = 0;
    std::unordered_set<std::string> keep;
    for (const auto& g : groups) {
        if (!g.keep) continue;
        ++kept;
        keep.insert(g.group);
        if (args.rollouts.empty())
            out << nlohmann::json{{"group", g.group}, {"assembly", g.assembly}, {"k", g.k}, {"passed", g.passed}}.dump()
                << '\n';
    }
    if (!args.rollouts.empty()) {
        std::ifstream rin(args.rollouts, std::ios::binary);
        if (!rin) {
            spdlog::error("{}: cannot open", args.rollouts);
            return kExitFailure;
        }
        std::string line;
        while (std::getline(rin, line)) {
            const auto j = nlohmann::json::parse(line, nullptr, false);
            if (j.is_discarded() || !j.is_object()) continue;
            std::string group = j.value("group", std::string());
            if (group.empty()) group = j.value("assembly", std::string());
            if (keep.count(group)) out << line << '\n';
        }
    }
    spdlog::info("pass@k filter: kept {} of {} groups (1 <= passed <= K-1)", kept, groups.size());
    return kExitOk;
}

}  // namespace

Runner add_filter(CLI::App& app) {
    auto args = std::make_shared<FilterArgs>();
    app.add_option("--rewards", args->rewards, "Rewards JSONL from `cadmate reward`")->required()->check(CLI::ExistingFile);
    app.add_option("--rollouts", args->rollouts, "Rollouts JSONL: write its lines of the kept groups")->check(CLI::ExistingFile);
    app.add_option("--out", args->out, "Output JSONL (default: stdout)");
    return [args] { return run_filter(*args); };
}

}  // namespace cadmate::cli
