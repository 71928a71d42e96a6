// `cadmate report`: a static HTML page over a rewards JSONL (SPEC 9) with, per rollout, the
// assembly's reference view and (given the rollouts) the final state from the standard
// views and the pose of its first contact in red, so a person can sort by reward and look.
#include <spdlog/spdlog.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <memory>

#include "cli/commands.hpp"
#include "data/dataset_io.hpp"
#include "execute/execute.hpp"
#include "render/render_job.hpp"
#include "report/html_report.hpp"

namespace fs = std::filesystem;

namespace cadmate::cli {
namespace {

struct ReportArgs {
    std::string dataset, rewards, rollouts, out;
    int size = 256;
    size_t max_images = 200;
    std::string images = "on";
    std::string framing = "spec";
};

int run_report(const ReportArgs& args) {
    ReportPage page;
    page.rewards_path = args.rewards;
    page.dataset_path = args.dataset;
    page.rows = read_rewards_rows(args.rewards);
    LoadOptions lo;
    lo.load_meshes = false;
    const Dataset dataset = load_dataset(args.dataset, lo);
    std::map<size_t, RolloutRecord> records;  // by line of the rollouts file
    if (!args.rollouts.empty())
        for (auto& r : read_rollouts_file(args.rollouts)) records.emplace(r.line, std::move(r));

    std::error_code ec;
    fs::create_directories(args.out, ec);
    if (ec) {
        spdlog::error("{}: cannot create the folder: {}", args.out, ec.message());
        return kExitFailure;
    }
    size_t rendered_rows = 0, unknown = 0, mismatched = 0;
    if (args.images == "on") {
        RenderOptions ro;
        ro.size = args.size;
        SceneRenderer r(ro);
        // Assemblies in order of first appearance; one loaded (with meshes) at a time.
        std::vector<std::string> order;
        std::map<std::string, std::vector<ReportRow*>> rows_of;
        for (ReportRow& row : page.rows) {
            if (row.assembly.empty()) continue;
            auto& v = rows_of[row.assembly];
            if (v.empty()) order.push_back(row.assembly);
            v.push_back(&row);
        }
        for (const std::string& id : order) {
            const Assembly* meta = dataset.find(id);
            if (!meta) {
                ++unknown;
                spdlog::warn("assembly {} is not in {} (or failed to load): its rows have no images", id, args.dataset);
                continue;
            }
            std::vector<std::string> warnings;
            const Assembly a = load_assembly(meta->dir, warnings);
            const AssemblyScene scene(a);
            GeometryCache cache;  // collision geometry, built only if a row has a contact
            std::shared_ptr<const AssemblyGeometry> geometry;
            const std::string dir = "img/" + safe_file_name(id);
            fs::create_directories(fs::path(args.out) / dir);
            r.set_hidden_edges(true);
            write_reference(r, scene, (fs::path(args.out) / dir / "reference.png").string(), {});
            r.set_hidden_edges(false);
            for (ReportRow* row : rows_of[id]) {
                row->reference_image = dir + "/reference.png";
                auto rec = records.find(row->rollout_line);
                if (rec == records.end() || rendered_rows >= args.max_images) continue;
                if (rec->second.assembly != id || !rec->second.error.empty()) {
                    ++mismatched;
                    continue;
                }
                const Execution ex = execute_rollout(a, parse_record(rec->second));
                const std::string prefix = fmt::format("{}/line{:05d}", dir, row->rollout_line);
                for (const auto& p : write_standard_views(r, scene, ex.final_poses, (fs::path(args.out) / prefix).string(),
                                                          args.framing == "fit"))
                    row->images.push_back(fs::relative(p, args.out).generic_string());
                // The first contact, from the rewards line (no sweep needed: it says where).
                const int part = a.part_index(row->contact_part);
                if (part >= 0 && ex.move_of_part[size_t(part)] >= 0 && a.part_index(row->contact_with) >= 0) {
                    if (!geometry) geometry = cache.get(a);
                    const Contact c{row->contact_action, row->contact_s, row->contact_with, 0.0};
                    const std::string png = prefix + "_contact.png";
                    write_contact_view(r, scene, *geometry, ex.moves[size_t(ex.move_of_part[size_t(part)])], c, row->eps,
                                       (fs::path(args.out) / png).string(), args.framing == "fit");
                    row->contact_image = png;
                }
                ++rendered_rows;
            }
        }
        if (!args.rollouts.empty() && rendered_rows >= args.max_images)
            page.notes.push_back(fmt::format("Final-state images for the first {} rollouts only (--max-images).",
                                             args.max_images));
        if (args.rollouts.empty())
            page.notes.push_back("No --rollouts given: only reference views (the final states need the rollouts).");
        if (mismatched)
            page.notes.push_back(fmt::format("{} rewards lines did not match their rollouts line (different assembly "
                                             "or a bad line): no final-state images for them.",
                                             mismatched));
        if (unknown) page.notes.push_back(fmt::format("{} assemblies are not in the dataset: no images.", unknown));
    }
    const std::string index = (fs::path(args.out) / "index.html").string();
    std::ofstream f(index, std::ios::binary);
    f << render_html(page);
    f.close();
    if (!f) {
        spdlog::error("{}: cannot write", index);
        return kExitFailure;
    }
    spdlog::info("{}: {} rows, final-state images for {} rollouts", index, page.rows.size(), rendered_rows);
    return kExitOk;
}

}  // namespace

Runner add_report(CLI::App& app) {
    auto args = std::make_shared<ReportArgs>();
    app.add_option("--dataset", args->dataset, "Dataset folder (SPEC 2)")->required();
    app.add_option("--rewards", args->rewards, "Rewards JSONL (SPEC 9, from cadmate reward)")->required();
    app.add_option("--out", args->out, "Output folder: index.html and img/")->required();
    app.add_option("--rollouts", args->rollouts, "The rollouts JSONL that was scored (for final-state images)");
    app.add_option("--size", args->size, "Image size in pixels")->capture_default_str()->check(CLI::Range(32, 2048));
    app.add_option("--max-images", args->max_images, "Render final states for at most this many rollouts")
        ->capture_default_str();
    app.add_option("--images", args->images, "on|off")->check(CLI::IsMember({"on", "off"}))->capture_default_str();
    app.add_option("--framing", args->framing, "spec|fit (see cadmate render)")
        ->check(CLI::IsMember({"spec", "fit"}))
        ->capture_default_str();
    return [args] { return run_report(*args); };
}

}  // namespace cadmate::cli
