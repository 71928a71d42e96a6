// Headless rendering (SPEC 8, issue 7): projection against a hand-computed pinhole model,
// colours where the parts are, the standard views, empty scenes, deterministic bytes,
// feature edges on meshes with known edges, the A.1 reference-view score on scenes with a
// known answer, the sweep-frame schedule, contact highlighting, and `cadmate render` run
// as a binary (files, determinism, collisions in red, ffmpeg, bad input).
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <nlohmann/json.hpp>

#include "data/dataset_io.hpp"
#include "mesh_builders.hpp"
#include "test_assemblies.hpp"
#include "render/assembly_scene.hpp"
#include "render/camera.hpp"
#include "render/contact_highlight.hpp"
#include "render/feature_edges.hpp"
#include "render/palette.hpp"
#include "render/png_io.hpp"
#include "render/reference_view.hpp"
#include "render/scene_renderer.hpp"
#include "render/sweep_frames.hpp"
#include "sweep/part_geometry.hpp"
#include "synth/synth.hpp"

namespace fs = std::filesystem;
using namespace cadmate;
using nlohmann::json;

namespace {

// ---- an independent pinhole model (no code from render/camera.cpp) ----------------------

struct Px {
    double x, y;
};

// Pixel coordinates (x right, y down, pixel (i, j) covering [i, i+1) x [j, j+1)) of world
// point p for a camera at `eye` looking at `target`, up +z, vertical = horizontal fov.
Px hand_project(const Vec3& eye, const Vec3& target, double fov_deg, int size, const Vec3& p) {
    const Vec3 f = (target - eye).normalized();
    const Vec3 r = f.cross(Vec3::UnitZ()).normalized();
    const Vec3 u = r.cross(f);
    const Vec3 d = p - eye;
    const double focal_px = 0.5 * size / std::tan(0.5 * fov_deg * M_PI / 180.0);
    return {0.5 * size + focal_px * d.dot(r) / d.dot(f), 0.5 * size - focal_px * d.dot(u) / d.dot(f)};
}

// Convex hull (counter-clockwise in y-up terms; we only use |distance|, so orientation is
// normalised below) and signed distance of a point to it (positive inside).
std::vector<Px> hull(std::vector<Px> p) {
    std::sort(p.begin(), p.end(), [](const Px& a, const Px& b) { return a.x != b.x ? a.x < b.x : a.y < b.y; });
    auto cross = [](const Px& o, const Px& a, const Px& b) { return (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x); };
    std::vector<Px> h(2 * p.size());
    size_t k = 0;
    for (size_t i = 0; i < p.size(); ++i) {
        while (k >= 2 && cross(h[k - 2], h[k - 1], p[i]) <= 0) --k;
        h[k++] = p[i];
    }
    for (size_t i = p.size() - 1, t = k + 1; i > 0; --i) {
        while (k >= t && cross(h[k - 2], h[k - 1], p[i - 1]) <= 0) --k;
        h[k++] = p[i - 1];
    }
    h.resize(k - 1);
    return h;
}

double signed_distance(const std::vector<Px>& h, const Px& q) {
    double inside = 1e300;
    bool in = true;
    for (size_t i = 0; i < h.size(); ++i) {
        const Px& a = h[i];
        const Px& b = h[(i + 1) % h.size()];
        const double ex = b.x - a.x, ey = b.y - a.y, len = std::hypot(ex, ey);
        const double side = (ex * (q.y - a.y) - ey * (q.x - a.x)) / len;  // > 0: left of a->b (inside, ccw)
        in = in && side >= 0;
        inside = std::min(inside, side);
    }
    if (in) return inside;
    double out = 1e300;  // distance to the boundary from outside
    for (size_t i = 0; i < h.size(); ++i) {
        const Px& a = h[i];
        const Px& b = h[(i + 1) % h.size()];
        const double ex = b.x - a.x, ey = b.y - a.y;
        const double t = std::clamp(((q.x - a.x) * ex + (q.y - a.y) * ey) / (ex * ex + ey * ey), 0.0, 1.0);
        out = std::min(out, std::hypot(q.x - a.x - t * ex, q.y - a.y - t * ey));
    }
    return -out;
}

bool is_background(const Rgb& c) { return c == kBackground; }
// The contact red under any shading (no palette colour is this red: orange has r/g = 2).
bool is_red(const Rgb& c) { return c.r > 80 && c.r > 2.5 * c.g && c.r > 2.5 * c.b; }

size_t count_if_px(const Image& img, const std::function<bool(const Rgb&)>& pred) {
    size_t n = 0;
    for (int y = 0; y < img.height; ++y)
        for (int x = 0; x < img.width; ++x) n += pred(img.at(x, y));
    return n;
}

SceneObject object(const RenderMesh& m, const Pose& p, const std::string& id) {
    SceneObject o;
    o.mesh = &m;
    o.pose = pose_transform(p);
    o.colour = part_colour(id);
    return o;
}

std::string slurp(const fs::path& p) {
    std::ifstream f(p, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(f), {});
}

// Each triangle split into four at its edge midpoints, `levels` times (shared midpoints,
// so the mesh stays closed).
Mesh subdivide(Mesh m, int levels) {
    for (int l = 0; l < levels; ++l) {
        std::map<std::pair<uint32_t, uint32_t>, uint32_t> mid;
        auto midpoint = [&](uint32_t a, uint32_t b) {
            const auto key = std::minmax(a, b);
            auto it = mid.find(key);
            if (it != mid.end()) return it->second;
            m.vertices.push_back(0.5f * (m.vertices[a] + m.vertices[b]));
            return mid[key] = uint32_t(m.vertices.size() - 1);
        };
        std::vector<std::array<uint32_t, 3>> out;
        for (const auto& t : m.triangles) {
            const uint32_t ab = midpoint(t[0], t[1]), bc = midpoint(t[1], t[2]), ca = midpoint(t[2], t[0]);
            out.push_back({t[0], ab, ca});
            out.push_back({ab, t[1], bc});
            out.push_back({ca, bc, t[2]});
            out.push_back({ab, bc, ca});
        }
        m.triangles = std::move(out);
    }
    return m;
}

Assembly synthetic(int parts, uint64_t seed) {
    SynthOptions o;
    o.seed = seed;
    o.min_parts = o.max_parts = parts;
    o.segments = 12;
    return synth_assembly(o, 0);
}

}  // namespace

// ---- camera -------------------------------------------------------------------------------

TEST(RenderCamera, StandardViewsAreSpec8) {
    for (int i = 0; i < 3; ++i) {
        const Camera c = standard_camera(i);
        const double az = std::array<double, 3>{45, 135, 315}[size_t(i)] * M_PI / 180.0;
        EXPECT_NEAR(c.eye.x(), 32 * std::cos(az), 1e-12);
        EXPECT_NEAR(c.eye.y(), 32 * std::sin(az), 1e-12);
        EXPECT_DOUBLE_EQ(c.eye.z(), 15.0);
        EXPECT_EQ(c.target, Vec3::Zero());
        EXPECT_EQ(c.up, Vec3::UnitZ());
        EXPECT_DOUBLE_EQ(c.fov_deg, 39.6);
        // The origin projects to the image centre; a point on the up axis above it.
        const Projected o = project(c, Vec3::Zero(), 100, 100);
        EXPECT_NEAR(o.x, 50, 1e-9);
        EXPECT_NEAR(o.y, 50, 1e-9);
        EXPECT_LT(project(c, Vec3(0, 0, 1), 100, 100).y, 50);
    }
}

TEST(RenderCamera, FitCameraKeepsDirectionAndFitsSphere) {
    const Camera c = fit_camera(standard_camera(1), Vec3(1, 2, 3), 20.0);
    EXPECT_NEAR(((c.eye - c.target).normalized() - standard_camera(1).eye.normalized()).norm(), 0, 1e-12);
    // Sphere of radius 20 subtends at most the half fov: asin(r / d) <= 19.8 degrees.
    EXPECT_LE(std::asin(20.0 / (c.eye - c.target).norm()) * 180 / M_PI, 19.8);
}

// ---- the renderer -------------------------------------------------------------------------

TEST(RenderScene, CubeLandsOnHandProjectedPixels) {
    const auto cube = build_render_mesh(test_meshes::cube(4.0));
    const Pose pose = {1.0, -0.5, 0.5, 0.0, 0.0, 0.4};
    const RigidTransform T = pose_transform(pose);
    struct Case {
        Camera cam;
        int size;
    };
    Camera close;
    close.eye = Vec3(9, -7, 6);
    close.target = Vec3(0.5, 0, 0);
    const std::vector<Case> cases = {{standard_camera(0), 256}, {close, 200}};
    for (const Case& c : cases) {
        RenderOptions ro;
        ro.size = c.size;
        SceneRenderer r(ro);
        const Image img = r.render({object(*cube, pose, "Part_0")}, c.cam);
        std::vector<Px> corners;
        for (int k = 0; k < 8; ++k) {
            const Vec3 local((k & 1) ? 2 : -2, (k & 2) ? 2 : -2, (k & 4) ? 2 : -2);
            corners.push_back(hand_project(c.cam.eye, c.cam.target, 39.6, c.size, T.apply(local)));
        }
        const std::vector<Px> h = hull(corners);
        size_t inside = 0, outside = 0;
        double x0 = 1e9, x1 = -1e9, y0 = 1e9, y1 = -1e9;
        for (int y = 0; y < img.height; ++y)
            for (int x = 0; x < img.width; ++x) {
                const double d = signed_distance(h, {x + 0.5, y + 0.5});
                const bool bg = is_background(img.at(x, y));
                // Away from the outline (edges are ~1.3 px, anti-aliasing smears one more).
                if (d > 2.0) EXPECT_FALSE(bg) << "pixel " << x << "," << y << " inside the cube is background";
                if (d < -2.0) EXPECT_TRUE(bg) << "pixel " << x << "," << y << " outside the cube is drawn";
                inside += d > 2.0;
                outside += d < -2.0;
                if (!bg) x0 = std::min(x0, x + 0.5), x1 = std::max(x1, x + 0.5), y0 = std::min(y0, y + 0.5), y1 = std::max(y1, y + 0.5);
            }
        EXPECT_GT(inside, 500u);
        EXPECT_GT(outside, 500u);
        double hx0 = 1e9, hx1 = -1e9, hy0 = 1e9, hy1 = -1e9;
        for (const Px& p : h) hx0 = std::min(hx0, p.x), hx1 = std::max(hx1, p.x), hy0 = std::min(hy0, p.y), hy1 = std::max(hy1, p.y);
        EXPECT_NEAR(x0, hx0, 1.5);
        EXPECT_NEAR(x1, hx1, 1.5);
        EXPECT_NEAR(y0, hy0, 1.5);
        EXPECT_NEAR(y1, hy1, 1.5);
    }
}

TEST(RenderScene, PartColoursAppearWhereThePartsAre) {
    const auto box = build_render_mesh(test_meshes::cube(2.0));
    Camera cam;
    cam.eye = Vec3(0, -20, 0.0001);
    cam.target = Vec3::Zero();
    const std::vector<std::pair<std::string, Pose>> parts = {{"Part_0", {-3, 0, 0, 0, 0, 0}},
                                                             {"Part_5", {3, 0, 0, 0, 0, 0}},
                                                             {"Part_12", {0, 0, 3, 0, 0, 0}}};
    std::vector<SceneObject> objs;
    for (const auto& [id, p] : parts) objs.push_back(object(*box, p, id));
    RenderOptions ro;
    ro.size = 200;
    SceneRenderer r(ro);
    const Image img = r.render(objs, cam);
    for (const auto& [id, p] : parts) {
        // The centre of the face towards the camera (y = -1 in the part frame).
        const Px c = hand_project(cam.eye, cam.target, 39.6, 200, Vec3(p[0], p[1] - 1, p[2]));
        const Rgb got = img.at(int(c.x), int(c.y));
        const Rgb want = part_colour(id);
        // Lambert shading scales the colour: same direction in RGB space, darker or equal.
        const Eigen::Vector3d g(got.r, got.g, got.b), w(want.r, want.g, want.b);
        EXPECT_GT(g.normalized().dot(w.normalized()), 0.999) << id;
        EXPECT_LE(g.norm(), w.norm() + 2) << id;
        EXPECT_GE(g.norm(), 0.34 * w.norm()) << id;
    }
    EXPECT_TRUE(is_background(img.at(100, 100)));  // between the three boxes
}

TEST(RenderScene, EmptySceneIsAllBackground) {
    RenderOptions ro;
    ro.size = 64;
    SceneRenderer r(ro);
    const Image img = r.render({}, standard_camera(0));
    ASSERT_EQ(img.width, 64);
    ASSERT_EQ(img.height, 64);
    EXPECT_EQ(count_if_px(img, is_background), 64u * 64u);
    // A part entirely behind the camera draws nothing either.
    const auto box = build_render_mesh(test_meshes::cube(1.0));
    const Image behind = r.render({object(*box, {64, 64, 30, 0, 0, 0}, "Part_1")}, standard_camera(0));
    EXPECT_EQ(count_if_px(behind, is_background), 64u * 64u);
}

TEST(RenderScene, ThreeStandardViewsDiffer) {
    const Assembly a = synthetic(6, 4);
    const AssemblyScene scene(a);
    RenderOptions ro;
    ro.size = 128;
    ro.supersample = 2;
    SceneRenderer r(ro);
    std::vector<Image> views;
    for (int v = 0; v < 3; ++v) views.push_back(r.render(scene.objects(scene.final_poses()), standard_camera(v)));
    for (int i = 0; i < 3; ++i) {
        EXPECT_GT(count_if_px(views[size_t(i)], [](const Rgb& c) { return !is_background(c); }), 500u);
        for (int j = i + 1; j < 3; ++j) {
            size_t diff = 0;
            for (int y = 0; y < 128; ++y)
                for (int x = 0; x < 128; ++x) diff += !(views[size_t(i)].at(x, y) == views[size_t(j)].at(x, y));
            EXPECT_GT(diff, 300u) << "views " << i << " and " << j;
        }
    }
}

TEST(RenderScene, SameInputSameBytes) {
    const Assembly a = synthetic(5, 9);
    const fs::path dir = fs::temp_directory_path() / ("cadmate-render-det-" + std::to_string(::getpid()));
    fs::create_directories(dir);
    std::vector<std::string> bytes;
    for (int run = 0; run < 2; ++run) {
        const AssemblyScene scene(a);  // fresh meshes, renderer and context each run
        RenderOptions ro;
        ro.size = 96;
        SceneRenderer r(ro);
        const fs::path p = dir / ("v" + std::to_string(run) + ".png");
        write_png(p.string(), r.render(scene.objects(scene.initial_poses()), standard_camera(1)));
        bytes.push_back(slurp(p));
        // Reading the file back gives the rendered pixels.
        EXPECT_EQ(read_png(p.string()).rgb, r.render(scene.objects(scene.initial_poses()), standard_camera(1)).rgb);
    }
    ASSERT_FALSE(bytes[0].empty());
    EXPECT_EQ(bytes[0].substr(1, 3), "PNG");
    EXPECT_EQ(bytes[0], bytes[1]);
    fs::remove_all(dir);
}

TEST(RenderScene, HiddenEdgesOnlyInsideTheSilhouette) {
    const auto cube = build_render_mesh(test_meshes::cube(4.0));
    const std::vector<SceneObject> objs = {object(*cube, {0, 0, 0, 0.3, 0.2, 0.1}, "Part_0")};
    RenderOptions ro;
    ro.size = 128;
    SceneRenderer r(ro);
    const Image off = r.render(objs, standard_camera(0));
    r.set_hidden_edges(true);
    const Image on = r.render(objs, standard_camera(0));
    size_t diff = 0;
    for (int y = 0; y < 128; ++y)
        for (int x = 0; x < 128; ++x)
            if (!(off.at(x, y) == on.at(x, y))) {
                ++diff;
                EXPECT_FALSE(is_background(off.at(x, y))) << "a hidden edge drawn over the background at " << x << "," << y;
            }
    EXPECT_GT(diff, 20u);  // the three hidden cube edges
}

TEST(RenderScene, ContactMaskPaintsTheOverlapRed) {
    // A peg 0.8 deep in a slab. Fine meshes (4 midpoint subdivisions) get red triangles
    // where they reach into the other part; coarse ones only get the marker points.
    const Mesh coarse_base = test_meshes::box(6, 6, 1), coarse_peg = test_meshes::box(1, 1, 3);
    const Mesh base = subdivide(coarse_base, 4), peg = subdivide(coarse_peg, 4);
    const auto gb = build_part_geometry(base), gp = build_part_geometry(peg);
    const RigidTransform tb = pose_transform({0, 0, 0, 0, 0, 0}), tp = pose_transform({0, 0, 1.2, 0, 0, 0});
    const ContactMasks m = contact_masks(*gp, tp, *gb, tb, 0.01);
    ASSERT_EQ(m.a.size(), peg.triangles.size());
    ASSERT_EQ(m.b.size(), base.triangles.size());
    EXPECT_FALSE(m.fallback);
    // Peg (world z = local + 1.2): triangles wholly below the slab top (z < 0.5) are marked,
    // those wholly above it by more than eps / 2 are not.
    for (size_t t = 0; t < peg.triangles.size(); ++t) {
        double lo = 1e9, hi = -1e9;
        for (uint32_t v : peg.triangles[t]) lo = std::min(lo, peg.vertices[v].z() + 1.2), hi = std::max(hi, peg.vertices[v].z() + 1.2);
        if (hi < 0.49) EXPECT_TRUE(m.a[t]) << t;
        if (lo > 0.51) EXPECT_FALSE(m.a[t]) << t;
    }
    // Slab: marked only on its top face under the peg's footprint (|x|, |y| < 0.5 + an edge).
    size_t marked_b = 0;
    for (size_t t = 0; t < base.triangles.size(); ++t) {
        if (!m.b[t]) continue;
        ++marked_b;
        for (uint32_t v : base.triangles[t]) {
            EXPECT_NEAR(base.vertices[v].z(), 0.5, 1e-6) << t;
            EXPECT_LE(std::abs(base.vertices[v].x()), 0.5 + 0.4) << t;
            EXPECT_LE(std::abs(base.vertices[v].y()), 0.5 + 0.4) << t;
        }
    }
    EXPECT_GT(marked_b, 0u);
    const ContactMasks c = contact_masks(*build_part_geometry(coarse_peg), tp, *build_part_geometry(coarse_base), tb, 0.01);
    EXPECT_EQ(std::count(c.a.begin(), c.a.end(), 1) + std::count(c.b.begin(), c.b.end(), 1), 0);
    EXPECT_FALSE(c.points.empty());
    // Points inside both solids: the peg's bottom inside the slab, the slab's top inside the peg.
    ASSERT_GT(m.points.size(), 50u);
    for (const Vec3& p : m.points) {
        EXPECT_LE(std::abs(p.x()), 0.5 + 1e-9);
        EXPECT_LE(std::abs(p.y()), 0.5 + 1e-9);
        EXPECT_GE(p.z(), -0.3 - 1e-9);
        EXPECT_LE(p.z(), 0.5 + 1e-9);
    }
    const auto rb = build_render_mesh(base), rp = build_render_mesh(peg);
    std::vector<SceneObject> objs = {object(*rb, {0, 0, 0, 0, 0, 0}, "Part_0"), object(*rp, {0, 0, 1.2, 0, 0, 0}, "Part_1")};
    RenderOptions ro;
    ro.size = 128;
    ro.supersample = 2;
    SceneRenderer r(ro);
    Camera cam;
    cam.eye = Vec3(5, -6, 7);
    EXPECT_EQ(count_if_px(r.render(objs, cam), is_red), 0u);
    objs[1].red = &m.a;
    objs[0].red = &m.b;
    // The peg's side triangles reach into the slab (their lower corners are inside), so
    // they are red above it too.
    EXPECT_GT(count_if_px(r.render(objs, cam), is_red), 10u);
    // The markers show through the slab from below, where no red triangle is visible.
    objs[0].red = objs[1].red = nullptr;
    cam.eye = Vec3(5, -6, -7);
    Markers mk;
    mk.points = m.points;
    EXPECT_EQ(count_if_px(r.render(objs, cam), is_red), 0u);
    EXPECT_GT(count_if_px(r.render(objs, cam, &mk), is_red), 10u);
}

// ---- feature edges, palette ---------------------------------------------------------------

TEST(RenderEdges, KnownMeshesHaveKnownFeatureEdges) {
    // Cube: 12 edges; the face diagonals are flat.
    EXPECT_EQ(classify_edges(weld(test_meshes::cube(1)), 30).feature.size(), 12u);
    // The same cube with every triangle owning its own corners (as many files store it).
    Mesh soup;
    const Mesh c = test_meshes::cube(1);
    for (const auto& t : c.triangles) {
        const uint32_t b = uint32_t(soup.vertices.size());
        for (uint32_t v : t) soup.vertices.push_back(c.vertices[v]);
        soup.triangles.push_back({b, b + 1, b + 2});
    }
    EXPECT_EQ(classify_edges(weld(soup), 30).feature.size(), 12u);
    // A 32-gon cylinder: the two rims only (sides meet at 11.25 degrees, caps are flat).
    const EdgeSets cyl = classify_edges(weld(test_meshes::cylinder(1, 2, 32, test_meshes::Polygon::Inscribed)), 30);
    EXPECT_EQ(cyl.feature.size(), 64u);
    // Smooth (two faces, small angle): 32 side seams, 32 quad diagonals, 64 cap spokes.
    EXPECT_EQ(cyl.smooth.size(), 32u + 32u + 64u);
    // ... and with a threshold below 11.25 degrees the 32 seams become feature edges too.
    EXPECT_EQ(classify_edges(weld(test_meshes::cylinder(1, 2, 32, test_meshes::Polygon::Inscribed)), 10).feature.size(),
              96u);
    // One lone triangle: three open edges.
    Mesh tri;
    tri.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
    tri.triangles = {{0, 1, 2}};
    EXPECT_EQ(classify_edges(weld(tri), 30).feature.size(), 3u);
    // A misoriented neighbour does not fake a crease: flip one triangle of a flat square.
    Mesh sq;
    sq.vertices = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
    sq.triangles = {{0, 1, 2}, {0, 2, 3}};
    EXPECT_EQ(classify_edges(weld(sq), 30).feature.size(), 4u);
    sq.triangles[1] = {0, 3, 2};
    EXPECT_EQ(classify_edges(weld(sq), 30).feature.size(), 4u);
}

TEST(RenderEdges, SilhouettesOfACylinderAreTwoSeams) {
    const auto m = build_render_mesh(test_meshes::cylinder(1, 2, 32, test_meshes::Polygon::Inscribed));
    std::vector<float> lines;
    append_silhouettes(*m, Vec3(50, 0.3, 0), lines);  // far away, level with the axis
    // The two side seams where the wall turns away (cap spokes: both faces on one side).
    EXPECT_EQ(lines.size(), 2u * 6u);
}

TEST(RenderPalette, OneColourPerPartIdEverywhere) {
    EXPECT_EQ(part_colour("Part_3"), part_colour("Part_3"));
    EXPECT_EQ(part_colour("Part_3"), part_colour("Part_03"));  // the same part number
    for (size_t i = 0; i < kPaletteSize; ++i)
        for (size_t j = i + 1; j < kPaletteSize; ++j)
            EXPECT_FALSE(part_colour("Part_" + std::to_string(i)) == part_colour("Part_" + std::to_string(j))) << i << " " << j;
    for (const Rgb& c : part_palette()) {
        EXPECT_FALSE(c == kContactRed);
        EXPECT_FALSE(c.r > 180 && c.g < 90 && c.b < 90) << "a red in the palette";
        EXPECT_LT(int(c.r) + c.g + c.b, 3 * 240) << "too close to the white background";
        EXPECT_GT(int(c.r) + c.g + c.b, 3 * 60) << "too close to the edge colour";
    }
    // Ids that are not Part_<n> still map into the palette, stably.
    const Rgb x = part_colour("socket");
    EXPECT_EQ(x, part_colour("socket"));
    EXPECT_NE(std::find(part_palette().begin(), part_palette().end(), x), part_palette().end());
}

// ---- A.1 reference view --------------------------------------------------------------------

TEST(RenderReference, ConvexPartShowsTheFacesTheCameraFaces) {
    Assembly a;
    a.id = "one-cube";
    a.base = "Part_0";
    Part p;
    p.id = "Part_0";
    p.mesh = std::make_shared<Mesh>(test_meshes::cube(2.0));
    a.parts.push_back(p);
    ReferenceViewOptions o;
    o.samples_per_part = 3000;
    const ReferenceView rv = choose_reference_view(a, {Pose{}}, o);
    ASSERT_EQ(rv.candidates.size(), 40u);
    for (const ViewScore& v : rv.candidates) {
        // From (32 cos az, 32 sin az, +-15) a convex cube shows the top or bottom face plus
        // one side face (az a multiple of 90 degrees) or two: area fractions 2/6 or 3/6.
        const double deg = std::fmod(v.azimuth_rad * 180 / M_PI + 1e-9, 90.0);
        const double expected = deg < 1e-6 ? 2.0 / 6.0 : 3.0 / 6.0;
        EXPECT_NEAR(v.visible[0], expected, 0.04) << v.azimuth_rad;
        // A_bbox: the hand-projected corners' bounding box in [0,1]^2.
        double x0 = 1e9, x1 = -1e9, y0 = 1e9, y1 = -1e9;
        for (int k = 0; k < 8; ++k) {
            const Px q = hand_project(v.camera.eye, Vec3::Zero(), 39.6, 1,
                                      Vec3((k & 1) ? 1 : -1, (k & 2) ? 1 : -1, (k & 4) ? 1 : -1));
            x0 = std::min(x0, q.x), x1 = std::max(x1, q.x), y0 = std::min(y0, q.y), y1 = std::max(y1, q.y);
        }
        EXPECT_NEAR(v.a_bbox, (x1 - x0) * (y1 - y0), 1e-9);
        EXPECT_NEAR(v.d_avg, std::hypot(32.0, 15.0), 1e-9);
        EXPECT_NEAR(v.s_area, v.a_bbox * std::sqrt(v.d_avg), 1e-12);
        EXPECT_NEAR(v.s_vis, v.visible[0], 1e-12);  // one part: min = mean
        EXPECT_NEAR(v.score, 0.5 * v.s_vis + 0.5 * v.s_area, 1e-12);
    }
}

TEST(RenderReference, PartHiddenFromAboveMakesABelowView) {
    // A small cube tucked under a wide plate: no upper camera sees it, every lower one does.
    Assembly a;
    a.id = "under";
    a.base = "Part_0";
    Part plate, cube;
    plate.id = "Part_0";
    plate.mesh = std::make_shared<Mesh>(test_meshes::box(10, 10, 0.2));
    cube.id = "Part_1";
    cube.mesh = std::make_shared<Mesh>(test_meshes::cube(1.0));
    cube.final_pose = {0, 0, -1.0, 0, 0, 0};
    a.parts = {plate, cube};
    const ReferenceView rv = choose_reference_view(a, {plate.final_pose, cube.final_pose});
    for (const ViewScore& v : rv.candidates) {
        if (v.height > 0) EXPECT_EQ(v.visible[1], 0.0);
        if (v.height < 0) EXPECT_GT(v.visible[1], 0.2);
    }
    EXPECT_LT(rv.chosen().height, 0);
    for (const ViewScore& v : rv.candidates) EXPECT_LE(v.score, rv.chosen().score);
}

TEST(RenderReference, SurfaceSamplesAreAreaUniformAndDeterministic) {
    const Mesh m = test_meshes::box(4, 1, 1);  // faces: 2 of 4x1, 2 of 4x1, 2 of 1x1 -> 18 units^2
    const auto s = surface_samples(m, 9000, 7);
    EXPECT_EQ(s, surface_samples(m, 9000, 7));
    size_t on_ends = 0;
    for (const Vec3& p : s) on_ends += std::abs(std::abs(p.x()) - 2.0) < 1e-6;
    EXPECT_NEAR(double(on_ends) / 9000.0, 2.0 / 18.0, 0.015);
}

// ---- sweep frames --------------------------------------------------------------------------

TEST(RenderFrames, ScheduleIsTheDenseSweepsAndKeepsEndsAndContacts) {
    Execution ex;
    ExecutedMove mv;
    mv.part = 1;
    mv.start = {0, 0, 5, 0, 0, 0};
    mv.actions = {{0, 0, -1.0, 0, 0, 0}, {0.25, 0, 0, 0, 0, 0}};
    mv.world = {Pose{}, mv.start};
    mv.placed = {1, 0};
    ex.moves.push_back(mv);
    const std::vector<double> radius = {1.0, 0.5};
    // Pure translations: n = ceil(length / step) steps per action, the first pose once.
    size_t dense = 0;
    auto all = sweep_frames(ex, radius, 0.1, 1, nullptr, &dense);
    EXPECT_EQ(dense, 1u + 10u + 3u);
    ASSERT_EQ(all.size(), dense);
    EXPECT_NEAR(all.back().world[1][0], 0.25, 1e-12);
    EXPECT_NEAR(all.back().world[1][2], 4.0, 1e-12);
    EXPECT_NEAR(all[5].world[1][2], 4.5, 1e-12);
    // Every 4th pose: 0, 4, 8, 12 and the last (13).
    auto some = sweep_frames(ex, radius, 0.1, 4, nullptr);
    ASSERT_EQ(some.size(), 5u);
    EXPECT_EQ(some.back().pose_index, 13u);
    // A contact at a scheduled pose marks it (and keeps it); one off the schedule is inserted.
    std::vector<TurnCollision> c(1);
    c[0].collided = true;
    c[0].contact = Contact{0, 0.3, "Part_0", 0.05};
    auto marked = sweep_frames(ex, radius, 0.1, 4, &c);
    ASSERT_EQ(marked.size(), 6u);
    EXPECT_TRUE(marked[1].contact);
    EXPECT_NEAR(marked[1].world[1][2], 4.7, 1e-12);
    c[0].contact->s = 0.33;
    auto inserted = sweep_frames(ex, radius, 0.1, 4, &c);
    ASSERT_EQ(inserted.size(), 6u);
    EXPECT_TRUE(inserted[1].contact);
    EXPECT_NEAR(inserted[1].world[1][2], 5 - 0.33, 1e-12);
    // state_after_move: the moving part at its end pose, the others as they were.
    const auto st = state_after_move(ex, 0);
    EXPECT_NEAR(st[1][2], 4.0, 1e-12);
    EXPECT_EQ(st[0], Pose{});
}

TEST(RenderPng, BadPathIsAnErrorNamingIt) {
    try {
        write_png("/nonexistent-dir/x.png", Image(4, 4));
        FAIL() << "no error";
    } catch (const std::exception& e) {
        EXPECT_NE(std::string(e.what()).find("/nonexistent-dir/x.png"), std::string::npos);
    }
    EXPECT_THROW(read_png("/nonexistent-dir/x.png"), std::runtime_error);
}

// ---- `cadmate render` as a binary ------------------------------------------------------------

namespace {

struct CliRun {
    int status = -1;
    std::string err;
};

CliRun run_cli(const std::string& args, const std::string& env = "") {
    const fs::path err = fs::temp_directory_path() / ("cadmate-render-cli-" + std::to_string(::getpid()) + ".err");
    const std::string cmd = env + " " + std::string(CADMATE_CLI_PATH) + " " + args + " >/dev/null 2>" + err.string();
    const int st = std::system(cmd.c_str());
    CliRun r;
    r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
    r.err = slurp(err);
    return r;
}

fs::path temp_dir(const std::string& name) {
    const fs::path d = fs::temp_directory_path() / ("cadmate-render-" + name + "-" + std::to_string(::getpid()));
    fs::remove_all(d);
    fs::create_directories(d);
    return d;
}

using test_assemblies::peg_on_slab;

}  // namespace

TEST(RenderCli, WritesEveryKindOfImageDeterministically) {
    const fs::path dir = temp_dir("all");
    const Assembly a = synthetic(3, 2);
    write_dataset((dir / "ds").string(), {a});
    const std::string args = "render --dataset " + (dir / "ds").string() + " --assembly " + a.id +
                             " --size 48 --supersample 2 --every 400 --samples 32 --no-ffmpeg --out ";
    ASSERT_EQ(run_cli(args + (dir / "o1").string()).status, 0);
    ASSERT_EQ(run_cli(args + (dir / "o2").string()).status, 0);
    const json m = json::parse(slurp(dir / "o1" / "render.json"));
    EXPECT_EQ(m["assembly"], a.id);
    EXPECT_EQ(m["rollout"]["source"], "ground truth");  // no --rollouts: the GT rollout
    std::vector<std::string> files = {"reference.png", "reference.json"};
    for (const auto& f : m["initial"]) files.push_back(f);
    EXPECT_EQ(m["initial"].size(), 3u);
    EXPECT_EQ(m["parts"].size(), a.parts.size());
    for (const auto& [id, f] : m["parts"].items()) files.push_back(f);
    EXPECT_EQ(m["turns"].size(), a.order.size());
    for (const auto& t : m["turns"])
        for (const auto& f : t["images"]) files.push_back(f);
    ASSERT_TRUE(m.contains("animation"));
    EXPECT_EQ(m["animation"]["format"], "png");
    const size_t frames = m["animation"]["frames"];
    EXPECT_GE(frames, a.order.size());  // at least every move's end pose
    for (size_t i = 0; i < frames; ++i) {
        char name[32];
        std::snprintf(name, sizeof name, "anim/frame_%05zu.png", i);
        files.push_back(name);
    }
    for (const auto& f : files) {
        ASSERT_TRUE(fs::exists(dir / "o1" / f)) << f;
        EXPECT_EQ(slurp(dir / "o1" / f), slurp(dir / "o2" / f)) << f << " differs between two runs";
    }
    const Image ref = read_png((dir / "o1" / "reference.png").string());
    EXPECT_EQ(ref.width, 48);
    const json rj = json::parse(slurp(dir / "o1" / "reference.json"));
    EXPECT_NEAR(rj["score"].get<double>(), 0.5 * rj["s_vis"].get<double>() + 0.5 * rj["s_area"].get<double>(), 1e-12);
    EXPECT_EQ(rj["candidates"].size(), 40u);
    fs::remove_all(dir);
}

TEST(RenderCli, CollisionFrameIsRedAtTheContact) {
    const fs::path dir = temp_dir("hit");
    write_dataset((dir / "ds").string(), {peg_on_slab()});
    // Down by 5 instead of 4: the peg ends 1 unit deep in the slab.
    std::ofstream(dir / "r.jsonl") << json{{"assembly", "peg-on-slab"}, {"mode", "plain"},
                                           {"text", "<trajectory>Select <|Part_1|> to assemble, <|begin_of_action|>"
                                                    "[0, 0, -5, 0, 0, 0]<|end_of_action|></trajectory>"}}
                                          .dump()
                                   << "\n";
    const CliRun r = run_cli("render --dataset " + (dir / "ds").string() + " --assembly peg-on-slab --rollouts " +
                             (dir / "r.jsonl").string() + " --size 64 --every 100 --samples 16 --no-ffmpeg --out " +
                             (dir / "o").string());
    ASSERT_EQ(r.status, 0) << r.err;
    const json m = json::parse(slurp(dir / "o" / "render.json"));
    EXPECT_EQ(m["rollout"]["source"], "file");
    const auto& contacts = m["animation"]["contacts"];
    ASSERT_EQ(contacts.size(), 1u);
    EXPECT_EQ(contacts[0]["with"], "Part_0");
    // The peg's bottom (z = 6 - 1.5 - 5 s) reaches the slab top (z = 0.5) at s = 0.8, and the
    // sweep's first colliding pose is within a step (0.01 / 5) after it plus eps / 5.
    EXPECT_NEAR(contacts[0]["s"].get<double>(), 0.8 + 0.01 / 5, 0.005);
    EXPECT_EQ(contacts[0]["file"], "contact_01.png");
    const Image hit = read_png((dir / "o" / "contact_01.png").string());
    EXPECT_GT(count_if_px(hit, is_red), 3u);
    char frame[32];
    std::snprintf(frame, sizeof frame, "frame_%05zu.png", contacts[0]["frame"].get<size_t>());
    EXPECT_EQ(slurp(dir / "o" / "contact_01.png"), slurp(dir / "o" / "anim" / frame));  // the same frame
    const Image first = read_png((dir / "o" / "anim" / "frame_00000.png").string());
    EXPECT_EQ(count_if_px(first, is_red), 0u);
    // Rendering again into the same folder with fewer frames leaves no frame of the first run.
    ASSERT_EQ(run_cli("render --dataset " + (dir / "ds").string() + " --assembly peg-on-slab --rollouts " +
                      (dir / "r.jsonl").string() + " --size 32 --every 1000 --samples 16 --no-ffmpeg --out " +
                      (dir / "o").string())
                  .status,
              0);
    const size_t frames = json::parse(slurp(dir / "o" / "render.json"))["animation"]["frames"];
    EXPECT_LT(frames, m["animation"]["frames"].get<size_t>());
    EXPECT_EQ(size_t(std::distance(fs::directory_iterator(dir / "o" / "anim"), fs::directory_iterator())), frames);
    fs::remove_all(dir);
}

TEST(RenderCli, FfmpegOnPathMakesAnMp4) {
    const fs::path dir = temp_dir("mp4");
    write_dataset((dir / "ds").string(), {peg_on_slab()});
    // A stand-in ffmpeg: records its arguments and writes its last one (the output file).
    fs::create_directories(dir / "bin");
    {
        std::ofstream f(dir / "bin" / "ffmpeg");
        f << "#!/bin/sh\necho \"$@\" > \"" << (dir / "args.txt").string() << "\"\nfor a; do last=\"$a\"; done\n"
          << "echo mp4 > \"$last\"\n";
    }
    fs::permissions(dir / "bin" / "ffmpeg", fs::perms::owner_all);
    const std::string args = "render --dataset " + (dir / "ds").string() +
                             " --assembly peg-on-slab --size 32 --every 200 --samples 16 --collisions off --out ";
    ASSERT_EQ(run_cli(args + (dir / "o").string(), "PATH=" + (dir / "bin").string() + ":$PATH").status, 0);
    const json m = json::parse(slurp(dir / "o" / "render.json"));
    EXPECT_EQ(m["animation"]["format"], "mp4");
    EXPECT_EQ(m["animation"]["path"], "anim.mp4");
    EXPECT_TRUE(fs::exists(dir / "o" / "anim.mp4"));
    EXPECT_FALSE(fs::exists(dir / "o" / "anim"));  // the frames are removed after encoding
    const std::string recorded = slurp(dir / "args.txt");
    EXPECT_NE(recorded.find("frame_%05d.png"), std::string::npos);
    EXPECT_NE(recorded.find("-framerate 12"), std::string::npos);
    // --no-ffmpeg keeps the PNG sequence; --max-frames thins the frames: the GT move is 4
    // units, 400 steps of 0.01, 401 poses: at most 10 frames -> one every 41 poses.
    ASSERT_EQ(run_cli("render --dataset " + (dir / "ds").string() +
                          " --assembly peg-on-slab --size 32 --every 1 --max-frames 10 --samples 16 --collisions off "
                          "--no-ffmpeg --out " + (dir / "p").string(),
                      "PATH=" + (dir / "bin").string() + ":$PATH")
                  .status,
              0);
    const json anim = json::parse(slurp(dir / "p" / "render.json"))["animation"];
    EXPECT_EQ(anim["format"], "png");
    EXPECT_EQ(anim["dense_poses"], 401);
    EXPECT_EQ(anim["every"], 41);
    EXPECT_EQ(anim["every_requested"], 1);
    EXPECT_EQ(anim["frames"], 11);  // poses 0, 41, ..., 369 and the end pose 400
    fs::remove_all(dir);
}

TEST(RenderCli, BadInputIsAClearErrorNamingIt) {
    const fs::path dir = temp_dir("bad");
    write_dataset((dir / "ds").string(), {peg_on_slab()});
    const std::string ds = (dir / "ds").string(), out = " --out " + (dir / "o").string();
    CliRun r = run_cli("render --dataset " + ds + " --assembly no-such-assembly" + out);
    EXPECT_EQ(r.status, 1);
    EXPECT_NE(r.err.find("no-such-assembly"), std::string::npos) << r.err;
    r = run_cli("render --dataset " + (dir / "missing").string() + " --assembly x" + out);
    EXPECT_EQ(r.status, 1);
    EXPECT_NE(r.err.find((dir / "missing").string()), std::string::npos) << r.err;
    r = run_cli("render --dataset " + ds + " --assembly peg-on-slab --rollouts " + (dir / "none.jsonl").string() + out);
    EXPECT_EQ(r.status, 1);
    EXPECT_NE(r.err.find("none.jsonl"), std::string::npos) << r.err;
    std::ofstream(dir / "r.jsonl") << json{{"assembly", "peg-on-slab"}, {"text", ""}}.dump() << "\n";
    r = run_cli("render --dataset " + ds + " --assembly peg-on-slab --rollouts " + (dir / "r.jsonl").string() +
                " --rollout-index 3" + out);
    EXPECT_EQ(r.status, 1);
    EXPECT_NE(r.err.find("--rollout-index 3"), std::string::npos) << r.err;
    fs::remove_all(dir);
}

TEST(RenderCli, UsageErrorsExitTwo) {
    const fs::path dir = temp_dir("usage");
    const std::string ds = (dir / "ds").string(), out = " --out " + (dir / "o").string();
    EXPECT_EQ(run_cli("render --dataset " + ds + " --assembly peg-on-slab").status, 2);  // --out missing
    EXPECT_EQ(run_cli("render --dataset " + ds + " --assembly peg-on-slab --size 0" + out).status, 2);
    EXPECT_EQ(run_cli("render --dataset " + ds + " --assembly peg-on-slab --rollout 1" + out).status, 2);
    fs::remove_all(dir);
}
