// The vision-mode images over host/render (SPEC 8): the three standard views of a state
// exactly as `cadmate render` draws them (standard cameras, no hidden edges, the render
// options given), and the A.1 reference view of the assembled design (hidden edges on, as
// render's reference.png). Meshes must be loaded. Not thread-safe (one GL context); only
// in builds with rendering (CADMATE_HAVE_RENDER).
#pragma once

#if CADMATE_HAVE_RENDER

#include <map>
#include <memory>
#include <utility>
#include <vector>

#include "render/assembly_scene.hpp"
#include "render/scene_renderer.hpp"
#include "rollout/state_views.hpp"

namespace cadmate::rollout {

class RenderedViews final : public StateViews {
public:
    // Throws std::invalid_argument unless options.size is a positive multiple of 32 (the
    // Qwen3-VL patch grid: 16-pixel patches merged 2 x 2, so no resize is needed).
    explicit RenderedViews(const RenderOptions& options);
    std::shared_ptr<const model::RgbImage> reference(const Assembly& a) override;
    model::StateImages views(const Assembly& a, const std::vector<Pose>& poses) override;

private:
    const AssemblyScene& scene(const Assembly& a);
    SceneRenderer renderer_;
    std::map<const Assembly*, std::unique_ptr<AssemblyScene>> scenes_;
    // Conversations often share a state (same turns, or none moved): its views are drawn once.
    std::map<std::pair<const Assembly*, std::vector<Pose>>, model::StateImages> recent_;
};

// cadmate::Image -> model::RgbImage (the same bytes).
std::shared_ptr<const model::RgbImage> to_rgb_image(Image image);

}  // namespace cadmate::rollout

#endif
