#include "rollout/rendered_views.hpp"

#if CADMATE_HAVE_RENDER

#include <algorithm>
#include <atomic>
#include <memory>
#include <exception>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>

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

RenderedViews::RenderedViews(const RenderOptions& options, int threads)
    : options_(checked(options)),
      threads_(threads > 0 ? threads : std::clamp(int(std::thread::hardware_concurrency()), 1, 16)),
      renderer_(options_) {}

RenderedViews::~RenderedViews() = default;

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

model::StateImages RenderedViews::draw(SceneRenderer& r, const Assembly& a, const std::vector<Pose>& poses) const {
    const auto objects = scenes_.at(&a)->objects(poses);
    r.set_hidden_edges(false);
    model::StateImages out;
    for (int v = 0; v < 3; ++v) out[size_t(v)] = to_rgb_image(r.render(objects, standard_camera(v)));
    return out;
}

const model::StateImages* RenderedViews::cached(const Key& key) const {
    if (const auto it = prefetched_.find(key); it != prefetched_.end()) return &it->second;
    if (const auto it = recent_.find(key); it != recent_.end()) return &it->second;
    return nullptr;
}

model::StateImages RenderedViews::views(const Assembly& a, const std::vector<Pose>& poses) {
    Key key = std::make_pair(&a, poses);
    if (const model::StateImages* hit = cached(key)) return *hit;
    scene(a);
    model::StateImages out = draw(renderer_, a, poses);
    ++states_drawn_;
    if (recent_.size() >= kRecentStates) recent_.clear();
    recent_.emplace(std::move(key), out);
    return out;
}

void RenderedViews::prefetch(const std::vector<StateRequest>& states) {
    std::map<Key, model::StateImages> ready;
    std::vector<Key> todo;
    for (const StateRequest& s : states) {
        Key key = std::make_pair(s.assembly, s.poses);
        if (ready.count(key)) continue;
        if (const model::StateImages* hit = cached(key)) {
            ready.emplace(key, *hit);
            continue;
        }
        scene(*s.assembly);  // (scenes_ is only read by the threads below)
        ready.emplace(key, model::StateImages{});
        todo.push_back(std::move(key));
    }
    const int n = std::min<int>(threads_, int(todo.size()));
    std::vector<model::StateImages> drawn(todo.size());
    std::atomic<size_t> next{0};
    std::exception_ptr error;
    std::mutex error_mutex;
    // The calling thread draws with renderer_ (its context is this thread's); every other
    // thread makes, binds and destroys a context of its own (a context is current on one
    // thread only). OSMesa's global state was set up by renderer_'s construction.
    auto work = [&](SceneRenderer* own) {
        try {
            std::unique_ptr<SceneRenderer> made;
            if (!own) own = (made = std::make_unique<SceneRenderer>(options_)).get();
            for (size_t i; (i = next.fetch_add(1)) < todo.size();) drawn[i] = draw(*own, *todo[i].first, todo[i].second);
        } catch (...) {
            const std::lock_guard<std::mutex> lock(error_mutex);
            if (!error) error = std::current_exception();
            next = todo.size();
        }
    };
    std::vector<std::thread> workers;
    for (int t = 1; t < n; ++t) workers.emplace_back(work, nullptr);
    if (!todo.empty()) work(&renderer_);
    for (auto& w : workers) w.join();
    if (error) std::rethrow_exception(error);
    for (size_t i = 0; i < todo.size(); ++i) ready[todo[i]] = std::move(drawn[i]);
    states_drawn_ += todo.size();
    prefetched_ = std::move(ready);
}

}  // namespace cadmate::rollout

#endif
