// Scene objects from an assembly (see the header).
#include "render/assembly_scene.hpp"

#include <map>
#include <stdexcept>

#include "render/palette.hpp"

namespace cadmate {

AssemblyScene::AssemblyScene(const Assembly& a, double feature_angle_deg) : a_(a) {
    std::map<const Mesh*, std::shared_ptr<const RenderMesh>> shared;  // parts may share one mesh
    for (const Part& p : a.parts) {
        if (!p.mesh) throw std::runtime_error("assembly " + a.id + ": part " + p.id + " has no mesh loaded");
        auto& m = shared[p.mesh.get()];
        if (!m) m = build_render_mesh(*p.mesh, feature_angle_deg);
        meshes_.push_back(m);
    }
}

std::vector<SceneObject> AssemblyScene::objects(const std::vector<Pose>& poses, int only,
                                                const std::vector<std::vector<uint8_t>>* red) const {
    std::vector<SceneObject> out;
    for (size_t i = 0; i < a_.parts.size() && i < poses.size(); ++i) {
        if (only >= 0 && int(i) != only) continue;
        SceneObject o;
        o.mesh = meshes_[i].get();
        o.pose = pose_transform(poses[i]);
        o.colour = part_colour(a_.parts[i].id);
        if (red && i < red->size() && !(*red)[i].empty()) o.red = &(*red)[i];
        out.push_back(o);
    }
    return out;
}

std::pair<Vec3, double> AssemblyScene::bounding_sphere(const std::vector<Pose>& poses, int only) const {
    Aabb box;
    for (size_t i = 0; i < a_.parts.size() && i < poses.size(); ++i) {
        if (only >= 0 && int(i) != only) continue;
        const Vec3 t(poses[i][0], poses[i][1], poses[i][2]);
        const double r = meshes_[i]->radius;
        box.extend(t - Vec3::Constant(r));
        box.extend(t + Vec3::Constant(r));
    }
    if (box.empty()) return {Vec3::Zero(), 1.0};
    const Vec3 c = box.centre();
    double r = 0;
    for (size_t i = 0; i < a_.parts.size() && i < poses.size(); ++i) {
        if (only >= 0 && int(i) != only) continue;
        r = std::max(r, (Vec3(poses[i][0], poses[i][1], poses[i][2]) - c).norm() + meshes_[i]->radius);
    }
    return {c, r};
}

std::vector<Pose> AssemblyScene::initial_poses() const {
    std::vector<Pose> p;
    for (const Part& q : a_.parts) p.push_back(q.initial_pose);
    return p;
}

std::vector<Pose> AssemblyScene::final_poses() const {
    std::vector<Pose> p;
    for (const Part& q : a_.parts) p.push_back(q.final_pose);
    return p;
}

}  // namespace cadmate
