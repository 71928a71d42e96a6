// `cadmate render`'s work for one assembly and (optionally) one rollout, and the pieces the
// report reuses: the reference image with its A.1 score, the standard views of a state,
// each part alone, and the sweep animation with collisions in red.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "data/assembly.hpp"
#include "parse/rollout_reader.hpp"
#include "render/assembly_scene.hpp"
#include "render/reference_view.hpp"
#include "render/scene_renderer.hpp"
#include "score/rewards.hpp"
#include "sweep/sweep.hpp"

namespace cadmate {

struct RenderJobOptions {
    RenderOptions view;                  // size, supersample, edge width
    bool reference_hidden_edges = true;  // the paper's reference images show hidden edges
    bool state_hidden_edges = false;
    bool fit = false;                    // false: SPEC 8's cameras; true: same directions, backed off to fit
    size_t every = 25;                   // one animation frame per `every` checked poses; 0 = no animation
    size_t max_frames = 1500;            // more would be needed: `every` is raised (render.json says so)
    double step = 0.01;                  // sweep step (SPEC 5 default: eps)
    double eps = 0.01;
    bool collisions = true;              // sweep for contacts (red in the animation)
    bool collide_with_all = false;
    bool ffmpeg = true;                  // MP4 when ffmpeg is on PATH
    int fps = 12;
    ReferenceViewOptions reference;
};

// Renders everything into `out_dir` (created) and returns the manifest written there as
// render.json. `rollout` null: the ground-truth rollout when the assembly has one, else
// only the reference, the initial state and the parts. Throws std::runtime_error on I/O
// failure (naming the file).
nlohmann::ordered_json render_assembly(const Assembly& a, const RolloutRecord* rollout, const std::string& out_dir,
                                       const RenderJobOptions& options);

// The three standard views of the parts at `poses`, written as `<prefix>_v045.png` etc.
// Returns the paths. `fit`: back the camera off to fit the scene. Appends a warning when a
// part leaves SPEC 8's frame.
std::vector<std::string> write_standard_views(SceneRenderer& r, const AssemblyScene& scene,
                                              const std::vector<Pose>& poses, const std::string& prefix, bool fit,
                                              std::vector<std::string>* warnings = nullptr);

// The reference view of the assembled parts: picks the view (A.1), renders it to `png`, and
// returns the score record (also the content of reference.json).
nlohmann::ordered_json write_reference(SceneRenderer& r, const AssemblyScene& scene, const std::string& png,
                                       const ReferenceViewOptions& options);

// Red triangles and X-ray marker points for a collision between parts `moving` and `other`
// at `world` (see contact_highlight.hpp).
struct ContactOverlay {
    std::vector<std::vector<uint8_t>> red;  // per part, empty = none
    Markers markers;
};
ContactOverlay contact_overlay(const Assembly& a, const AssemblyGeometry& g, const std::vector<Pose>& world, int moving,
                               int other, double eps);

// Every part's pose at a contact reported for move `mv` (action index and s of SPEC 9).
std::vector<Pose> contact_world(const ExecutedMove& mv, const Contact& c);

// Standard view 45 of the state at a contact, the collision in red, written to `png`.
void write_contact_view(SceneRenderer& r, const AssemblyScene& scene, const AssemblyGeometry& g,
                        const ExecutedMove& mv, const Contact& c, double eps, const std::string& png, bool fit);

// Parts whose bounding box leaves the image of `camera` (or reaches behind it).
size_t parts_out_of_frame(const AssemblyScene& scene, const std::vector<Pose>& poses, const Camera& camera);

// "<name>" with every character outside [A-Za-z0-9._-] replaced by '_' (file names from ids).
std::string safe_file_name(const std::string& name);

}  // namespace cadmate
