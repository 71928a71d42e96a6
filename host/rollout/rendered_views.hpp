// The vision-mode images over host/render (SPEC 8): the three standard views of a state
// exactly as `cadmate render` draws them (standard cameras, no hidden edges, the render
// options given), and the A.1 reference view of the assembled design (hidden edges on, as
// render's reference.png). Meshes must be loaded. Not thread-safe (its callers are the
// rollout loop's one thread); prefetch draws the distinct states of a turn on up to
// `threads` threads, one GL context each (OSMesa binds a context to one thread). Only in
// builds with rendering (CADMATE_HAVE_RENDER).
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
    // threads: the most renderers prefetch runs at once (0: the hardware's threads, <= 16).
    explicit RenderedViews(const RenderOptions& options, int threads = 0);
    ~RenderedViews() override;
    std::shared_ptr<const model::RgbImage> reference(const Assembly& a) override;
    model::StateImages views(const Assembly& a, const std::vector<Pose>& poses) override;
    void prefetch(const std::vector<StateRequest>& states) override;
    // States drawn so far (three views each), by views() and prefetch together.
    size_t states_drawn() const { return states_drawn_; }

private:
    using Key = std::pair<const Assembly*, std::vector<Pose>>;
    const AssemblyScene& scene(const Assembly& a);
    // Views already drawn (by the last prefetch or recently by views()), or null.
    const model::StateImages* cached(const Key& key) const;
    model::StateImages draw(SceneRenderer& r, const Assembly& a, const std::vector<Pose>& poses) const;
    RenderOptions options_;
    int threads_;
    SceneRenderer renderer_;
    std::map<const Assembly*, std::unique_ptr<AssemblyScene>> scenes_;
    // Conversations often share a state (same turns, or none moved): its views are drawn once.
    std::map<Key, model::StateImages> recent_;
    std::map<Key, model::StateImages> prefetched_;  // the last prefetch's states
    size_t states_drawn_ = 0;
};

// cadmate::Image -> model::RgbImage (the same bytes).
std::shared_ptr<const model::RgbImage> to_rgb_image(Image image);

}  // namespace cadmate::rollout

#endif
