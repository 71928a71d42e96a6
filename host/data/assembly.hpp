// In-memory form of a cadmate-assembly/1 dataset (SPEC 2). Loading validates
// everything SPEC 2 lists; an assembly that fails validation is kept out of
// `assemblies` and its errors are recorded in `failed` so rollouts naming it get a
// clear error line instead of a silent score.
#pragma once

#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/mesh.hpp"
#include "core/pose.hpp"

namespace cadmate {

struct Part {
    std::string id;          // "Part_<n>"
    std::string mesh_path;   // as written in assembly.json (relative to the assembly dir)
    std::shared_ptr<const Mesh> mesh;
    Pose initial_pose{};
    Pose final_pose{};
    bool has_trajectory = false;
    std::vector<Action> trajectory;
};

struct Assembly {
    std::string id;
    std::string dir;         // absolute or dataset-relative folder holding assembly.json
    std::string base;        // id of the part that never moves
    std::vector<Part> parts;
    bool has_order = false;
    std::vector<std::string> order;  // ground-truth assembly order of the movable parts
    std::map<std::string, std::string> images;  // e.g. "reference" -> "images/reference.png"
    bool overlap_flag = false;  // checks.overlap_flag: parts interpenetrate at the assembled pose

    // Index of a part by id, or -1.
    int part_index(const std::string& part_id) const;
    int base_index() const { return part_index(base); }
    size_t movable_count() const { return parts.empty() ? 0 : parts.size() - 1; }
};

struct Dataset {
    std::string root;
    std::vector<Assembly> assemblies;             // sorted by id (manifest order if given)
    std::map<std::string, std::string> failed;    // assembly id (or path) -> error text
    std::vector<std::string> warnings;            // "file: message" lines

    std::map<std::string, size_t> index;          // id -> position in assemblies

    // Rebuild `index` after changing `assemblies`.
    void reindex();
    const Assembly* find(const std::string& id) const;
};

}  // namespace cadmate
