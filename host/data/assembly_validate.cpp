// validate_assembly: SPEC 2's rules between fields (errors) and the mesh checks that only
// warn (open meshes, origin off the box centre, assembly not normalised).
#include <cmath>
#include <filesystem>
#include <map>
#include <set>
#include <sstream>

#include "core/pose.hpp"
#include "data/dataset_io.hpp"
#include "data/errors.hpp"

namespace cadmate {
namespace {

std::string num(double v) {
    std::ostringstream s;
    s.precision(10);
    s << v;
    return s.str();
}

std::string vec(const Eigen::Vector3d& v) {
    std::ostringstream s;
    s.precision(10);
    s << '(' << v.x() << ", " << v.y() << ", " << v.z() << ')';
    return s.str();
}

std::string pose_text(const Pose& p) {
    std::string s = "[";
    for (size_t k = 0; k < 6; ++k) s += (k ? ", " : "") + num(p[k]);
    return s + "]";
}

// Part_<n>, n a decimal number without leading zeros (so <|Part_n|> names one part).
bool valid_part_id(const std::string& id) {
    if (id.rfind("Part_", 0) != 0) return false;
    const std::string n = id.substr(5);
    if (n.empty() || n.size() > 9) return false;
    if (n.size() > 1 && n[0] == '0') return false;
    for (const char c : n)
        if (c < '0' || c > '9') return false;
    return true;
}

std::string part_where(size_t i) { return "parts[" + std::to_string(i) + "]"; }

void check_finite(const Pose& p, const std::string& file, const std::string& where) {
    for (size_t k = 0; k < 6; ++k)
        if (!std::isfinite(p[k]))
            throw DataError(file, where + "[" + std::to_string(k) + "]", "expected a finite number, got " + num(p[k]));
}

void mesh_warnings(const Assembly& a, const std::string& file, std::vector<std::string>& warnings) {
    const std::filesystem::path dir = std::filesystem::path(file).parent_path();
    Aabb assembled;
    bool all_meshes = true;
    std::set<const Mesh*> seen;
    for (size_t i = 0; i < a.parts.size(); ++i) {
        const Part& p = a.parts[i];
        if (!p.mesh) {
            all_meshes = false;
            continue;
        }
        const std::string mesh_file = (dir / p.mesh_path).string();
        const std::string who = " (" + part_where(i) + ", " + p.id + ")";
        const Aabb box = mesh_bounds(*p.mesh);
        if (seen.insert(p.mesh.get()).second) {  // a shared mesh is reported once
            const MeshTopology topo = mesh_topology(*p.mesh);
            if (topo.open_edges > 0) {
                warnings.push_back(mesh_file + ": mesh not closed: " + std::to_string(topo.open_edges) +
                                   " open edges (and " + std::to_string(topo.nonmanifold_edges) +
                                   " non-manifold edges)" + who);
            } else if (topo.nonmanifold_edges > 0) {
                warnings.push_back(mesh_file + ": mesh not manifold: " + std::to_string(topo.nonmanifold_edges) +
                                   " edges used by three or more triangles (no open edges)" + who);
            }
            if (!box.empty()) {
                const double size = box.size().maxCoeff();
                if ((box.centre().array().abs() > 1e-3 * size).any())
                    warnings.push_back(mesh_file + ": mesh origin is not at its bounding-box centre: centre " +
                                       vec(box.centre()) + ", largest side " + num(size) + who);
            }
        }
        const RigidTransform T = pose_transform(p.final_pose);
        for (const auto& v : p.mesh->vertices) assembled.extend(T.apply(v.cast<double>()));
    }
    if (!all_meshes || assembled.empty()) return;
    // SPEC 1: assembled, the largest box side is 10 and the box is centred at the origin.
    const double side = assembled.size().maxCoeff();
    if (std::abs(side - 10.0) > 0.1)
        warnings.push_back(file + ": dataset not normalised: assembled bounding box largest side is " + num(side) +
                           ", expected 10 (within 1%)");
    if ((assembled.centre().array().abs() > 0.01 * side).any())
        warnings.push_back(file + ": dataset not normalised: assembled bounding box centre is " + vec(assembled.centre()) +
                           ", expected the origin (within 1% of the largest side)");
}

}  // namespace

void validate_assembly(const Assembly& a, const std::string& file, std::vector<std::string>& warnings,
                       double pose_tolerance) {
    if (a.id.empty()) throw DataError(file, "id", "must not be empty");
    if (a.parts.empty()) throw DataError(file, "parts", "must list at least one part");

    std::map<std::string, size_t> by_id;
    for (size_t i = 0; i < a.parts.size(); ++i) {
        const Part& p = a.parts[i];
        const std::string w = part_where(i);
        if (!valid_part_id(p.id))
            throw DataError(file, w + ".id", "\"" + p.id + "\" is not of the form Part_<n> (n >= 0, no leading zeros)");
        if (const auto [it, fresh] = by_id.emplace(p.id, i); !fresh)
            throw DataError(file, w + ".id", "duplicate part id " + p.id + " (also " + part_where(it->second) + ")");
        if (p.mesh_path.empty()) throw DataError(file, w + ".mesh", "must not be empty");
        check_finite(p.initial_pose, file, w + ".initial_pose");
        check_finite(p.final_pose, file, w + ".final_pose");
        for (size_t t = 0; t < p.trajectory.size(); ++t)
            check_finite(p.trajectory[t], file, w + ".trajectory[" + std::to_string(t) + "]");
    }

    const auto base_it = by_id.find(a.base);
    if (base_it == by_id.end()) throw DataError(file, "base", "\"" + a.base + "\" is not the id of a part");

    for (size_t i = 0; i < a.parts.size(); ++i) {
        const Part& p = a.parts[i];
        const std::string w = part_where(i);
        if (i == base_it->second) {
            if (!p.trajectory.empty())
                throw DataError(file, w + ".trajectory",
                                "the base part " + p.id + " never moves: its trajectory must be empty, it has " +
                                    std::to_string(p.trajectory.size()) + " actions");
            for (size_t k = 0; k < 6; ++k)
                if (std::abs(p.initial_pose[k] - p.final_pose[k]) > pose_tolerance)
                    throw DataError(file, w + ".final_pose[" + std::to_string(k) + "]",
                                    "the base part " + p.id + " never moves: final_pose " + pose_text(p.final_pose) +
                                        " differs from initial_pose " + pose_text(p.initial_pose));
            continue;
        }
        if (!p.has_trajectory) continue;
        Pose end = p.initial_pose;
        for (const Action& act : p.trajectory) end = add(end, act);
        for (size_t k = 0; k < 6; ++k)
            if (!(std::abs(end[k] - p.final_pose[k]) <= pose_tolerance))
                throw DataError(file, w + ".trajectory",
                                "initial_pose + sum(trajectory) = " + pose_text(end) + " differs from final_pose " +
                                    pose_text(p.final_pose) + " in component " + std::to_string(k) + " by " +
                                    num(std::abs(end[k] - p.final_pose[k])) + " (tolerance " + num(pose_tolerance) + ")");
    }

    if (a.has_order) {
        std::map<std::string, size_t> listed;
        for (size_t j = 0; j < a.order.size(); ++j) {
            const std::string& id = a.order[j];
            const std::string w = "order[" + std::to_string(j) + "]";
            if (!by_id.count(id)) throw DataError(file, w, "\"" + id + "\" is not the id of a part");
            if (id == a.base) throw DataError(file, w, "lists the base part " + id + ", which never moves");
            if (const auto [it, fresh] = listed.emplace(id, j); !fresh)
                throw DataError(file, w, id + " is listed twice (also order[" + std::to_string(it->second) + "])");
        }
        for (const Part& p : a.parts)
            if (p.id != a.base && !listed.count(p.id))
                throw DataError(file, "order", "must list every movable part once: " + p.id + " is missing");
    }

    mesh_warnings(a, file, warnings);
}

}  // namespace cadmate
