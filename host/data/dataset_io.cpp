// load_dataset / load_assembly / write_dataset / write_assembly (SPEC 2). Assemblies load
// in parallel (TBB) into per-assembly slots that are merged in a fixed order, so the result
// (assemblies, failures, warnings) does not depend on scheduling.
#include "data/dataset_io.hpp"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <exception>
#include <filesystem>
#include <map>
#include <optional>

#include "data/assembly_json.hpp"
#include "data/errors.hpp"
#include "data/file_util.hpp"
#include "data/manifest.hpp"

namespace cadmate {
namespace {

namespace fs = std::filesystem;

std::string assembly_file(const std::string& dir) { return (fs::path(dir) / "assembly.json").string(); }
std::string part_where(size_t i) { return "parts[" + std::to_string(i) + "]"; }

// Runs f(i) for i in [0, n) in parallel; rethrows the exception of the lowest failing i so the
// error reported never depends on which thread finished first.
template <typename F>
void parallel_each(size_t n, F&& f) {
    std::vector<std::exception_ptr> errors(n);
    tbb::parallel_for(size_t(0), n, [&](size_t i) {
        try {
            f(i);
        } catch (...) {
            errors[i] = std::current_exception();
        }
    });
    for (auto& e : errors)
        if (e) std::rethrow_exception(e);
}

// Loads every distinct mesh file of `a` once (parts naming the same file share the Mesh).
void load_meshes(Assembly& a, const std::string& file, const LoadOptions& options, std::vector<std::string>& warnings) {
    std::vector<std::string> paths;        // distinct mesh files, in part order
    std::vector<size_t> slot(a.parts.size());
    std::map<std::string, size_t> seen;
    for (size_t i = 0; i < a.parts.size(); ++i) {
        const Part& p = a.parts[i];
        if (p.mesh_path.empty()) throw DataError(file, part_where(i) + ".mesh", "must not be empty");
        const std::string mesh_file = (fs::path(a.dir) / p.mesh_path).string();
        std::error_code ec;
        if (!fs::is_regular_file(mesh_file, ec))
            throw DataError(file, part_where(i) + ".mesh", "mesh file not found: " + mesh_file);
        const auto [it, fresh] = seen.emplace(mesh_file, paths.size());
        if (fresh) paths.push_back(mesh_file);
        slot[i] = it->second;
    }
    if (!options.load_meshes) return;

    struct Loaded {
        std::shared_ptr<const Mesh> mesh;
        MeshLoadInfo info;
        std::exception_ptr error;
    };
    std::vector<Loaded> loaded(paths.size());
    tbb::parallel_for(size_t(0), paths.size(), [&](size_t k) {
        try {
            loaded[k].mesh = std::make_shared<const Mesh>(load_mesh(paths[k], &loaded[k].info));
        } catch (...) {
            loaded[k].error = std::current_exception();
        }
    });
    for (size_t i = 0; i < a.parts.size(); ++i) {
        Loaded& l = loaded[slot[i]];
        if (l.error) {
            try {
                std::rethrow_exception(l.error);
            } catch (const DataError& e) {
                throw DataError(file, part_where(i) + ".mesh", e.what());
            }
        }
        a.parts[i].mesh = l.mesh;
    }
    for (size_t k = 0; k < paths.size(); ++k) {
        const MeshLoadInfo& info = loaded[k].info;
        if (info.degenerate_dropped)
            warnings.push_back(paths[k] + ": " + std::to_string(info.degenerate_dropped) +
                               " degenerate triangles dropped (repeated vertex index)");
        for (const auto& w : info.warnings) warnings.push_back(w);
    }
}

Assembly load_assembly_impl(const std::string& dir, std::vector<std::string>& warnings, const LoadOptions& options,
                            std::string* id_out) {
    const std::string file = assembly_file(dir);
    std::error_code ec;
    if (!fs::is_regular_file(file, ec)) throw DataError(file, "", "not found");
    Assembly a = detail::assembly_from_json_text(detail::read_file(file), file, id_out);
    a.dir = dir;
    std::vector<std::string> local;  // only a valid assembly's warnings are kept
    load_meshes(a, file, options, local);
    validate_assembly(a, file, local, options.pose_tolerance);
    warnings.insert(warnings.end(), local.begin(), local.end());
    return a;
}

// One assembly folder to load, from the manifest or the folder scan.
struct Job {
    std::string dir;
    std::string folder;                      // path as listed / folder name (for failure keys)
    std::optional<std::string> manifest_id;  // set in manifest mode
    size_t manifest_line = 0;
};

struct Result {
    std::optional<Assembly> assembly;
    std::string id;  // from assembly.json, when it got that far
    std::string error;
    std::vector<std::string> warnings;
};

void add_failure(Dataset& ds, const std::string& key, const std::string& fallback, const std::string& msg) {
    if (ds.failed.emplace(key, msg).second) return;
    if (ds.failed.emplace(fallback, msg).second) return;
    for (int n = 2;; ++n)
        if (ds.failed.emplace(fallback + "#" + std::to_string(n), msg).second) return;
}

// Ids become folder names under the dataset root: relative, no "." or ".." or empty parts.
void check_id_is_path(const std::string& id, const std::string& file, const std::string& where) {
    bool ok = !id.empty() && id.front() != '/' && id.back() != '/' && id.find('\\') == std::string::npos;
    for (size_t b = 0; ok && b <= id.size();) {
        size_t e = id.find('/', b);
        if (e == std::string::npos) e = id.size();
        const std::string part = id.substr(b, e - b);
        ok = !part.empty() && part != "." && part != "..";
        b = e + 1;
    }
    if (!ok)
        throw DataError(file, where, "assembly id \"" + id + "\" cannot be a folder name (it must be a relative path "
                                     "without empty, '.' or '..' parts)");
}

}  // namespace

Assembly load_assembly(const std::string& dir, std::vector<std::string>& warnings, const LoadOptions& options) {
    return load_assembly_impl(dir, warnings, options, nullptr);
}

Dataset load_dataset(const std::string& root, const LoadOptions& options) {
    Dataset ds;
    ds.root = root;
    std::error_code ec;
    if (!fs::is_directory(root, ec)) throw DataError(root, "", "dataset folder not found");

    std::vector<Job> jobs;
    const std::string manifest = (fs::path(root) / "manifest.jsonl").string();
    const bool use_manifest = fs::exists(manifest, ec);
    if (use_manifest) {
        for (auto& e : detail::parse_manifest(detail::read_file(manifest), manifest, ds.failed))
            jobs.push_back({(fs::path(root) / e.path).lexically_normal().string(), e.path, e.id, e.line});
    } else {
        for (const auto& entry : fs::directory_iterator(root, ec)) {
            std::error_code ec2;
            if (entry.is_directory(ec2) && fs::is_regular_file(entry.path() / "assembly.json", ec2))
                jobs.push_back({entry.path().lexically_normal().string(), entry.path().filename().string(), {}, 0});
        }
        if (ec) throw DataError(root, "", "cannot list the folder: " + ec.message());
        std::sort(jobs.begin(), jobs.end(), [](const Job& a, const Job& b) { return a.folder < b.folder; });
    }

    std::vector<Result> results(jobs.size());
    tbb::parallel_for(size_t(0), jobs.size(), [&](size_t i) {
        const Job& job = jobs[i];
        Result& r = results[i];
        try {
            Assembly a = load_assembly_impl(job.dir, r.warnings, options, &r.id);
            if (job.manifest_id && a.id != *job.manifest_id)
                throw DataError(assembly_file(job.dir), "id",
                                "\"" + a.id + "\" does not match the manifest id \"" + *job.manifest_id +
                                    "\" (manifest.jsonl line " + std::to_string(job.manifest_line) + ")");
            r.assembly = std::move(a);
        } catch (const DataError& e) {
            r.error = e.what();
        } catch (const std::exception& e) {
            r.error = assembly_file(job.dir) + ": " + e.what();
        }
    });

    std::map<std::string, std::string> folder_of_id;  // scan mode: first folder per id wins
    for (size_t i = 0; i < jobs.size(); ++i) {
        Result& r = results[i];
        const Job& job = jobs[i];
        if (!r.assembly) {
            const std::string key = job.manifest_id ? *job.manifest_id : (r.id.empty() ? job.folder : r.id);
            add_failure(ds, key, job.folder, r.error);
            continue;
        }
        if (!job.manifest_id) {
            const auto [it, fresh] = folder_of_id.emplace(r.assembly->id, job.folder);
            if (!fresh) {
                add_failure(ds, job.folder, job.folder,
                            DataError(assembly_file(job.dir), "id",
                                      "duplicate assembly id \"" + r.assembly->id + "\" (also in folder " + it->second + ")")
                                .what());
                continue;
            }
        }
        ds.warnings.insert(ds.warnings.end(), r.warnings.begin(), r.warnings.end());
        ds.assemblies.push_back(std::move(*r.assembly));
    }
    if (!use_manifest)
        std::stable_sort(ds.assemblies.begin(), ds.assemblies.end(),
                         [](const Assembly& a, const Assembly& b) { return a.id < b.id; });
    ds.reindex();
    return ds;
}

void write_assembly(const std::string& dir, const Assembly& a) {
    const std::string file = assembly_file(dir);
    std::vector<std::string> ignored;
    validate_assembly(a, file, ignored);
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (ec) throw DataError(dir, "", "cannot create the folder: " + ec.message());

    std::map<std::string, const Mesh*> written;  // mesh file -> the mesh written there
    for (size_t i = 0; i < a.parts.size(); ++i) {
        const Part& p = a.parts[i];
        const std::string mesh_file = (fs::path(dir) / p.mesh_path).string();
        if (!p.mesh) {
            if (!fs::is_regular_file(mesh_file, ec))
                throw DataError(file, part_where(i) + ".mesh", "no mesh in memory and no file at " + mesh_file);
            continue;
        }
        if (const auto it = written.find(mesh_file); it != written.end()) {
            const Mesh& m = *it->second;
            if (it->second != p.mesh.get() &&
                (m.vertices != p.mesh->vertices || m.triangles != p.mesh->triangles))
                throw DataError(file, part_where(i) + ".mesh",
                                "two different meshes are given the same file " + p.mesh_path);
            continue;
        }
        fs::create_directories(fs::path(mesh_file).parent_path(), ec);
        write_mesh(mesh_file, *p.mesh);
        written.emplace(mesh_file, p.mesh.get());
    }
    detail::write_file(file, detail::assembly_to_json(a).dump(2) + "\n");
}

void write_dataset(const std::string& root, const std::vector<Assembly>& assemblies) {
    const std::string manifest_file = (fs::path(root) / "manifest.jsonl").string();
    std::map<std::string, size_t> seen;
    for (size_t i = 0; i < assemblies.size(); ++i) {
        const std::string where = "assemblies[" + std::to_string(i) + "].id";
        check_id_is_path(assemblies[i].id, manifest_file, where);
        if (const auto [it, fresh] = seen.emplace(assemblies[i].id, i); !fresh)
            throw DataError(manifest_file, where,
                            "duplicate assembly id \"" + assemblies[i].id + "\" (also assemblies[" +
                                std::to_string(it->second) + "])");
    }
    std::error_code ec;
    fs::create_directories(root, ec);
    if (ec) throw DataError(root, "", "cannot create the folder: " + ec.message());
    parallel_each(assemblies.size(), [&](size_t i) {
        write_assembly((fs::path(root) / assemblies[i].id).string(), assemblies[i]);
    });
    std::string lines;
    for (const Assembly& a : assemblies)
        lines += nlohmann::ordered_json{{"id", a.id}, {"path", a.id}}.dump() + "\n";
    detail::write_file(manifest_file, lines);
}

}  // namespace cadmate
