// `cadmate synth --out DIR [--count N] [--seed S] [--parts MIN-MAX]` (SPEC 11).
#include <spdlog/spdlog.h>

#include <chrono>
#include <memory>
#include <regex>

#include "cli/commands.hpp"
#include "data/dataset_io.hpp"
#include "synth/synth.hpp"

namespace cadmate::cli {
namespace {

struct SynthArgs {
    std::string out;
    std::string parts = "2-15";
    std::string mesh_format = "obj";
    SynthOptions options;
};

int run_synth(SynthArgs& args) {
    static const std::regex range(R"(^\s*(\d{1,2})\s*-\s*(\d{1,2})\s*$)");
    std::smatch m;
    if (!std::regex_match(args.parts, m, range)) {
        spdlog::error("--parts: expected MIN-MAX such as 2-15, got \"{}\"", args.parts);
        return kExitUsage;
    }
    args.options.min_parts = std::stoi(m[1]);
    args.options.max_parts = std::stoi(m[2]);
    if (args.options.min_parts < 2 || args.options.max_parts > 15 || args.options.min_parts > args.options.max_parts) {
        spdlog::error("--parts: need 2 <= MIN <= MAX <= 15, got {}", args.parts);
        return kExitUsage;
    }
    args.options.mesh_ext = args.mesh_format;
    const auto t0 = std::chrono::steady_clock::now();
    const auto assemblies = synth_dataset(args.options);
    write_dataset(args.out, assemblies);
    size_t parts = 0, tris = 0;
    for (const auto& a : assemblies)
        for (const auto& p : a.parts) {
            ++parts;
            tris += p.mesh->triangles.size();
        }
    spdlog::info("wrote {} assemblies ({} parts, {} triangles) to {} in {:.2f} s", assemblies.size(), parts, tris,
                 args.out, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    return kExitOk;
}

}  // namespace

Runner add_synth(CLI::App& app) {
    auto args = std::make_shared<SynthArgs>();
    app.add_option("--out", args->out, "Output dataset folder")->required();
    app.add_option("--count", args->options.count, "Number of assemblies")->capture_default_str()->check(CLI::Range(1, 10000000));
    app.add_option("--seed", args->options.seed, "Seed (assembly i of a seed is always the same)")->capture_default_str();
    app.add_option("--parts", args->parts, "Parts per assembly, base included: MIN-MAX within 2-15")->capture_default_str();
    app.add_option("--segments", args->options.segments, "Cylinder tessellation (>= 8)")->capture_default_str()->check(CLI::Range(8, 4096));
    app.add_option("--triangle-budget", args->options.triangle_budget, "Max triangles per assembly (0 = none)")->capture_default_str();
    app.add_option("--part-triangles", args->options.part_triangles,
                   "Aim each part at about this many triangles (0 = from --segments)")
        ->capture_default_str();
    app.add_option("--mesh-format", args->mesh_format, "obj|ply|stl")->check(CLI::IsMember({"obj", "ply", "stl"}))->capture_default_str();
    return [args] { return run_synth(*args); };
}

}  // namespace cadmate::cli
