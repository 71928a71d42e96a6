#include "rollout/rendered_views.hpp"

#if CADMATE_HAVE_RENDER

#include <stdexcept>
#include <string>

#include "render/camera.hpp"
#include "render/reference_view.hpp"

namespace cadmate::rollout {
namespace {

constexpr size_t kRecentStates = 32;  // at most ~3 x 32 images of 448^2 held (~58 MB)

RenderOptions checked(const RenderOptions& o) {
    if (o.size <= 0 || o.size % 32 != 0)
        throw std::invalid_argument("vision images: size " + std::to_string(o.size) + " is not a positive multiple of 32");
    return o;
}

}  // namespace

std::shared_ptr<const model::RgbImage> to_rgb_image(Image image) {
    auto out = std::make_shared<model::RgbImage>();
    out->width = image.width;
    out->height = image.height;
    out->rgb = std::move(image.rgb);
    return out;
}

RenderedViews::RenderedViews(const RenderOptions& options) : renderer_(checked(options)) {}

const AssemblyScene& RenderedViews::scene(const Assembly& a) {
    auto& s = scenes_[&a];
    if (!s) s = std::make_unique<AssemblyScene>(a);
    return *s;
}

std::shared_ptr<const model::RgbImage> RenderedViews::reference(const Assembly& a) {
    const AssemblyScene& sc = scene(a);
    const std::vector<Pose> poses = sc.final_poses();
    const ReferenceView rv = choose_reference_view(a, poses);
    renderer_.set_hidden_edges(true);
    Image img = renderer_.render(sc.objects(poses), rv.chosen().camera);
    renderer_.set_hidden_edges(false);
    return to_rgb_image(std::move(img));
}

model::StateImages RenderedViews::views(const Assembly& a, const std::vector<Pose>& poses) {
    const auto key = std::make_pair(&a, poses);
    if (const auto it = recent_.find(key); it != recent_.end()) return it->second;
    const AssemblyScene& sc = scene(a);
    const auto objects = sc.objects(poses);
    renderer_.set_hidden_edges(false);
    model::StateImages out;
    for (int v = 0; v < 3; ++v) out[size_t(v)] = to_rgb_image(renderer_.render(objects, standard_camera(v)));
    if (recent_.size() >= kRecentStates) recent_.clear();
    recent_.emplace(key, out);
    return out;
}

}  // namespace cadmate::rollout

#endif
