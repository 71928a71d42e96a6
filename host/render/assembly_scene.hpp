// An assembly ready to draw: one RenderMesh per distinct part mesh (built once), and the
// scene objects for any set of part poses, each part in its palette colour.
#pragma once

#include <memory>
#include <vector>

#include "data/assembly.hpp"
#include "render/scene_renderer.hpp"

namespace cadmate {

class AssemblyScene {
public:
    // Throws std::runtime_error naming the part when a part has no mesh loaded.
    explicit AssemblyScene(const Assembly& a, double feature_angle_deg = kDefaultFeatureAngleDeg);

    const Assembly& assembly() const { return a_; }
    const RenderMesh& mesh(size_t part) const { return *meshes_[part]; }

    // Parts at `poses` (parallel to Assembly::parts); `only` >= 0 keeps that part alone.
    // `red`, when given, is parallel to the parts (an empty mask = no highlight).
    std::vector<SceneObject> objects(const std::vector<Pose>& poses, int only = -1,
                                     const std::vector<std::vector<uint8_t>>* red = nullptr) const;

    // World bounding sphere (centre, radius) of the parts at `poses` (a loose fit: the
    // union of each part's bounding sphere), for framing.
    std::pair<Vec3, double> bounding_sphere(const std::vector<Pose>& poses, int only = -1) const;

    std::vector<Pose> initial_poses() const;
    std::vector<Pose> final_poses() const;

private:
    const Assembly& a_;
    std::vector<std::shared_ptr<const RenderMesh>> meshes_;
};

}  // namespace cadmate
