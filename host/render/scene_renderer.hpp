// Draws a list of posed part meshes from one camera into an RGB image: white background,
// headlight Lambert shading in each part's colour, dark visible feature edges and
// silhouettes, optionally light hidden feature edges, and red triangles where a contact
// mask says so. Anti-aliased by rendering `supersample` times larger and box-filtering down,
// which is deterministic (no jitter, no driver MSAA).
#pragma once

#include <memory>
#include <vector>

#include "render/camera.hpp"
#include "render/image.hpp"
#include "render/palette.hpp"
#include "render/render_mesh.hpp"

namespace cadmate {

class GlContext;

struct RenderOptions {
    int size = 512;            // output width and height in pixels
    int supersample = 3;       // rendered at size * supersample (at most 8192), then box-filtered
    bool hidden_edges = false; // draw feature edges hidden behind surfaces, light grey
    bool silhouettes = true;   // outlines of curved surfaces (smooth edges turning away)
    double edge_px = 1.3;      // edge width in output pixels
};

struct SceneObject {
    const RenderMesh* mesh = nullptr;
    RigidTransform pose;                          // part-local -> world
    Rgb colour;
    const std::vector<uint8_t>* red = nullptr;    // optional: 1 per triangle drawn in kContactRed
};

// Points drawn over everything (no depth test): markers for what the surfaces hide, such
// as the inside of a collision.
struct Markers {
    std::vector<Vec3> points;  // world
    Rgb colour = kContactRed;
    double size_px = 3.0;
};

class SceneRenderer {
public:
    explicit SceneRenderer(const RenderOptions& options);
    ~SceneRenderer();
    SceneRenderer(const SceneRenderer&) = delete;
    SceneRenderer& operator=(const SceneRenderer&) = delete;

    const RenderOptions& options() const { return opt_; }
    void set_hidden_edges(bool on) { opt_.hidden_edges = on; }
    Image render(const std::vector<SceneObject>& objects, const Camera& camera, const Markers* markers = nullptr);

private:
    RenderOptions opt_;
    std::unique_ptr<GlContext> gl_;
};

// Box filter: each output pixel is the rounded mean of a factor x factor block of `rgba`.
Image downsample(const std::vector<uint8_t>& rgba, int width, int height, int factor);

}  // namespace cadmate
