// `cadmate validate --dataset D`: load a dataset with every SPEC 2 check, print what is wrong.
#include <spdlog/spdlog.h>

#include <memory>

#include "cli/commands.hpp"
#include "data/dataset_io.hpp"

namespace cadmate::cli {

Runner add_validate(CLI::App& app) {
    auto dir = std::make_shared<std::string>();
    app.add_option("--dataset", *dir, "Dataset folder")->required();
    return [dir] {
        const Dataset d = load_dataset(*dir);
        for (const auto& w : d.warnings) spdlog::warn("{}", w);
        for (const auto& [id, err] : d.failed) spdlog::error("{}: {}", id, err);
        size_t parts = 0;
        for (const auto& a : d.assemblies) parts += a.parts.size();
        spdlog::info("{}: {} assemblies loaded ({} parts), {} failed, {} warnings", *dir, d.assemblies.size(), parts,
                     d.failed.size(), d.warnings.size());
        return d.failed.empty() ? kExitOk : kExitFailure;
    };
}

}  // namespace cadmate::cli
