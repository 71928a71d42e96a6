// Orchestration of `cadmate render` (see the header). File layout under the output folder:
//   reference.png, reference.json        A.1 reference view and its score
//   initial_v045.png, _v135, _v315       the initial (disassembled) state, standard views
//   turn_01_v045.png, ...                the state after each executed turn
//   parts/<id>.png                       each part alone
//   anim/frame_00000.png ... | anim.mp4  the sweep animation (standard view 45)
//   contact_01.png, ...                  each move's first contact (also an animation frame)
//   render.json                          the manifest of all of it
#include "render/render_job.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <cctype>
#include <cstdint>
#include <filesystem>
#include <fstream>

#include "data/embedded_default.hpp"
#include "execute/execute.hpp"
#include "render/animation_writer.hpp"
#include "render/contact_highlight.hpp"
#include "render/gl_context.hpp"
#include "render/png_io.hpp"
#include "render/sweep_frames.hpp"
#include "sweep/sweep.hpp"

namespace fs = std::filesystem;
using nlohmann::ordered_json;

namespace cadmate {
namespace {

std::string view_tag(int i) { return fmt::format("v{:03d}", int(kStandardAzimuthsDeg[size_t(i)])); }

void write_json(const std::string& path, const ordered_json& j) {
    std::ofstream f(path, std::ios::binary);
    f << j.dump(2) << "\n";
    if (!f) throw std::runtime_error(path + ": cannot write");
}

std::string rel(const std::string& path, const std::string& root) { return fs::relative(path, root).generic_string(); }

ordered_json camera_json(const Camera& c) {
    return {{"eye", {c.eye.x(), c.eye.y(), c.eye.z()}}, {"target", {c.target.x(), c.target.y(), c.target.z()}},
            {"up", {c.up.x(), c.up.y(), c.up.z()}}, {"fov_deg", c.fov_deg}};
}

// Sphere around every pose a rollout passes through: per action the translation is linear,
// so the action end points bound it (rotations turn parts about their centres).
std::pair<Vec3, double> rollout_sphere(const AssemblyScene& scene, const Execution& ex) {
    std::vector<Pose> all = scene.initial_poses();
    std::vector<double> radius;
    const Assembly& a = scene.assembly();
    for (size_t i = 0; i < a.parts.size(); ++i) radius.push_back(scene.mesh(i).radius);
    for (const ExecutedMove& mv : ex.moves) {
        Pose p = mv.start;
        for (const Action& act : mv.actions) {
            p = add(p, act);
            all.push_back(p);
            radius.push_back(scene.mesh(size_t(mv.part)).radius);
        }
    }
    Aabb box;
    for (size_t i = 0; i < all.size(); ++i) {
        const Vec3 t(all[i][0], all[i][1], all[i][2]);
        box.extend(t - Vec3::Constant(radius[i]));
        box.extend(t + Vec3::Constant(radius[i]));
    }
    const Vec3 c = box.centre();
    double r = 0;
    for (size_t i = 0; i < all.size(); ++i) r = std::max(r, (Vec3(all[i][0], all[i][1], all[i][2]) - c).norm() + radius[i]);
    return {c, r};
}

ordered_json render_animation(SceneRenderer& r, const AssemblyScene& scene, const Execution& ex,
                              const RenderJobOptions& opt, const std::string& out_dir) {
    const Assembly& a = scene.assembly();
    std::vector<TurnCollision> contacts(ex.moves.size());
    std::shared_ptr<const AssemblyGeometry> geometry;
    if (opt.collisions) {
        GeometryCache cache;
        geometry = cache.get(a);
        SweepOptions so;
        so.eps = opt.eps;
        so.step = opt.step;
        so.collide_with_all = opt.collide_with_all;
        for (size_t m = 0; m < ex.moves.size(); ++m) contacts[m] = sweep_move(a, *geometry, ex.moves[m], so);
    }
    std::vector<double> radius;
    for (size_t i = 0; i < a.parts.size(); ++i) radius.push_back(scene.mesh(i).radius);
    // A long or wildly rotating rollout can have millions of poses: thin the frames to
    // max_frames rather than render for hours.
    size_t dense = 0;
    sweep_frames(ex, radius, opt.step, SIZE_MAX, nullptr, &dense);
    size_t every = std::max<size_t>(opt.every, 1);
    if (opt.max_frames > 0 && dense / every > opt.max_frames) {
        every = (dense + opt.max_frames - 1) / opt.max_frames;
        spdlog::warn("animation: {} poses at --every {} would be {} frames; one every {} instead (--max-frames {})",
                     dense, opt.every, dense / opt.every, every, opt.max_frames);
    }
    const std::vector<SweepFrame> frames = sweep_frames(ex, radius, opt.step, every, &contacts);

    Camera cam = standard_camera(0);
    if (opt.fit) {
        const auto [c, rad] = rollout_sphere(scene, ex);
        cam = fit_camera(cam, c, rad);
    }
    AnimationWriter writer(out_dir + "/anim");
    ordered_json contact_list = ordered_json::array();
    r.set_hidden_edges(opt.state_hidden_edges);
    for (size_t fi = 0; fi < frames.size(); ++fi) {
        const SweepFrame& f = frames[fi];
        ContactOverlay overlay;
        if (f.contact && geometry) {
            const ExecutedMove& mv = ex.moves[f.move];
            const Contact& c = *contacts[f.move].contact;
            overlay = contact_overlay(a, *geometry, f.world, mv.part, a.part_index(c.with), opt.eps);
        }
        const Image img = r.render(scene.objects(f.world, -1, &overlay.red), cam, &overlay.markers);
        writer.add(img);
        if (f.contact && geometry) {
            // Kept as its own file: the frames themselves go when they become an MP4.
            const ExecutedMove& mv = ex.moves[f.move];
            const Contact& c = *contacts[f.move].contact;
            const std::string file = fmt::format("contact_{:02d}.png", f.move + 1);
            write_png(out_dir + "/" + file, img);
            contact_list.push_back({{"move", f.move + 1}, {"part", a.parts[size_t(mv.part)].id}, {"with", c.with},
                                    {"action", c.action}, {"s", c.s}, {"depth", c.depth}, {"frame", fi},
                                    {"file", file}});
        }
    }
    const AnimationWriter::Result res = writer.finish(opt.ffmpeg, out_dir + "/anim.mp4", opt.fps);
    if (!res.note.empty()) spdlog::warn("{}", res.note);
    ordered_json j = {{"format", res.format}, {"path", rel(res.path, out_dir)}, {"frames", frames.size()},
                      {"dense_poses", dense}, {"every", every}, {"every_requested", opt.every}, {"step", opt.step},
                      {"camera", camera_json(cam)}, {"collisions", opt.collisions ? "on" : "off"}};
    if (opt.collisions) j["eps"] = opt.eps;
    j["contacts"] = contact_list;
    return j;
}

// Names this job writes that a later run might not overwrite: turn_<d>_v<d>.png,
// contact_<d>.png, frame_<d>.png, anim.mp4.
bool stale_name(const std::string& n) {
    if (n == "anim.mp4") return true;
    if (n.size() < 5 || n.compare(n.size() - 4, 4, ".png") != 0) return false;
    std::string stem = n.substr(0, n.size() - 4);
    for (const char* prefix : {"turn_", "contact_", "frame_"}) {
        const std::string p = prefix;
        if (stem.compare(0, p.size(), p) != 0 || stem.size() == p.size()) continue;
        stem = stem.substr(p.size());
        if (p == "turn_") {  // <digits>_v<digits>
            const size_t u = stem.find("_v");
            if (u == std::string::npos || u == 0 || u + 2 == stem.size()) return false;
            stem.erase(u, 2);
        }
        return stem.find_first_not_of("0123456789") == std::string::npos;
    }
    return false;
}

// Files of an earlier run into the same folder that this run might not overwrite (fewer
// turns, frames or contacts): without this, ffmpeg would pick up old frames.
void remove_stale_outputs(const std::string& out_dir) {
    std::error_code ec;
    for (const std::string& dir : std::vector<std::string>{out_dir, out_dir + "/anim"}) {
        if (!fs::is_directory(dir, ec)) continue;
        std::vector<fs::path> stale;
        for (const auto& e : fs::directory_iterator(dir, ec))
            if (e.is_regular_file(ec) && stale_name(e.path().filename().string())) stale.push_back(e.path());
        for (const auto& p : stale) fs::remove(p, ec);
    }
}

}  // namespace

std::string safe_file_name(const std::string& name) {
    std::string s = name;
    for (char& c : s)
        if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '_' || c == '-')) c = '_';
    return s.empty() ? "_" : s;
}

ContactOverlay contact_overlay(const Assembly& a, const AssemblyGeometry& g, const std::vector<Pose>& world, int moving,
                               int other, double eps) {
    ContactOverlay o;
    o.red.resize(a.parts.size());
    if (moving < 0 || other < 0 || size_t(moving) >= g.size() || size_t(other) >= g.size() || !g[size_t(moving)] ||
        !g[size_t(other)])
        return o;
    ContactMasks m = contact_masks(*g[size_t(moving)], pose_transform(world[size_t(moving)]), *g[size_t(other)],
                                   pose_transform(world[size_t(other)]), eps);
    o.red[size_t(moving)] = std::move(m.a);
    o.red[size_t(other)] = std::move(m.b);
    o.markers.points = std::move(m.points);
    return o;
}

std::vector<Pose> contact_world(const ExecutedMove& mv, const Contact& c) {
    std::vector<Pose> w = mv.world;
    Pose p = mv.start;
    for (size_t i = 0; i < c.action && i < mv.actions.size(); ++i) p = add(p, mv.actions[i]);
    if (c.action < mv.actions.size()) p = lerp_action(p, mv.actions[c.action], c.s);
    w[size_t(mv.part)] = p;
    return w;
}

void write_contact_view(SceneRenderer& r, const AssemblyScene& scene, const AssemblyGeometry& g,
                        const ExecutedMove& mv, const Contact& c, double eps, const std::string& png, bool fit) {
    const Assembly& a = scene.assembly();
    const std::vector<Pose> world = contact_world(mv, c);
    const ContactOverlay o = contact_overlay(a, g, world, mv.part, a.part_index(c.with), eps);
    Camera cam = standard_camera(0);
    if (fit) {
        const auto [centre, radius] = scene.bounding_sphere(world);
        cam = fit_camera(cam, centre, radius);
    }
    write_png(png, r.render(scene.objects(world, -1, &o.red), cam, &o.markers));
}

size_t parts_out_of_frame(const AssemblyScene& scene, const std::vector<Pose>& poses, const Camera& cam) {
    constexpr int kRes = 1000;
    size_t out = 0;
    for (size_t i = 0; i < poses.size() && i < scene.assembly().parts.size(); ++i) {
        const Aabb& b = scene.mesh(i).box;
        if (b.empty()) continue;
        const RigidTransform T = pose_transform(poses[i]);
        bool outside = false;
        for (int k = 0; k < 8 && !outside; ++k) {
            const Vec3 corner((k & 1) ? b.hi.x() : b.lo.x(), (k & 2) ? b.hi.y() : b.lo.y(), (k & 4) ? b.hi.z() : b.lo.z());
            const Projected p = project(cam, T.apply(corner), kRes, kRes);
            outside = !p.in_front || p.x < 0 || p.x > kRes || p.y < 0 || p.y > kRes;
        }
        out += outside;
    }
    return out;
}

std::vector<std::string> write_standard_views(SceneRenderer& r, const AssemblyScene& scene,
                                              const std::vector<Pose>& poses, const std::string& prefix, bool fit,
                                              std::vector<std::string>* warnings) {
    std::vector<std::string> paths;
    const auto objects = scene.objects(poses);
    const auto [centre, radius] = scene.bounding_sphere(poses);
    for (int v = 0; v < 3; ++v) {
        Camera cam = standard_camera(v);
        if (fit) cam = fit_camera(cam, centre, radius);
        const std::string path = prefix + "_" + view_tag(v) + ".png";
        if (!fit && warnings) {
            const size_t lost = parts_out_of_frame(scene, poses, cam);
            if (lost)
                warnings->push_back(fmt::format("{}: {} part(s) reach outside SPEC 8's standard frame (--framing fit "
                                                "backs the camera off)",
                                                fs::path(path).filename().string(), lost));
        }
        write_png(path, r.render(objects, cam));
        paths.push_back(path);
    }
    return paths;
}

ordered_json write_reference(SceneRenderer& r, const AssemblyScene& scene, const std::string& png,
                             const ReferenceViewOptions& options) {
    const Assembly& a = scene.assembly();
    const std::vector<Pose> poses = scene.final_poses();
    const ReferenceView rv = choose_reference_view(a, poses, options);
    const ViewScore& v = rv.chosen();
    write_png(png, r.render(scene.objects(poses), v.camera));
    ordered_json vis = ordered_json::object();
    for (size_t i = 0; i < a.parts.size(); ++i) vis[a.parts[i].id] = v.visible[i];
    ordered_json cands = ordered_json::array();
    for (const ViewScore& c : rv.candidates)
        cands.push_back({{"azimuth_deg", c.azimuth_rad * 180.0 / M_PI}, {"height", c.height}, {"score", c.score},
                         {"s_vis", c.s_vis}, {"s_area", c.s_area}});
    return {{"assembly", a.id},
            {"image", fs::path(png).filename().string()},
            {"azimuth_deg", v.azimuth_rad * 180.0 / M_PI},
            {"height", v.height},
            {"hemisphere", v.height >= 0 ? "upper" : "lower"},
            {"camera", camera_json(v.camera)},
            {"score", v.score},
            {"s_vis", v.s_vis},
            {"s_area", v.s_area},
            {"a_bbox", v.a_bbox},
            {"d_avg", v.d_avg},
            {"visible_ratio", vis},
            {"samples_per_part", options.samples_per_part},
            {"formula", "score = 0.5 s_vis + 0.5 s_area; s_vis = 0.7 min r_i + 0.3 mean r_i; s_area = a_bbox sqrt(d_avg)"},
            {"candidates", cands}};
}

ordered_json render_assembly(const Assembly& a, const RolloutRecord* rollout, const std::string& out_dir,
                             const RenderJobOptions& opt) {
    std::error_code ec;
    fs::create_directories(out_dir + "/parts", ec);
    if (ec) throw std::runtime_error(out_dir + ": cannot create the folder: " + ec.message());
    remove_stale_outputs(out_dir);
    const AssemblyScene scene(a);
    SceneRenderer r(opt.view);
    std::vector<std::string> warnings;

    ordered_json m;
    m["assembly"] = a.id;
    m["renderer"] = GlContext::renderer_string();
    m["size"] = opt.view.size;
    m["supersample"] = r.options().supersample;
    m["framing"] = opt.fit ? "fit" : "spec";

    // Reference.
    r.set_hidden_edges(opt.reference_hidden_edges);
    ordered_json ref = write_reference(r, scene, out_dir + "/reference.png", opt.reference);
    write_json(out_dir + "/reference.json", ref);
    m["reference"] = {{"image", "reference.png"}, {"score_file", "reference.json"}, {"score", ref["score"]},
                      {"azimuth_deg", ref["azimuth_deg"]}, {"hemisphere", ref["hemisphere"]}};

    // Initial state, and each part alone (at its initial orientation, centred, camera fitted:
    // at SPEC 8's distance a lone part would be a few pixels wide).
    r.set_hidden_edges(opt.state_hidden_edges);
    ordered_json initial = ordered_json::array();
    for (const auto& p : write_standard_views(r, scene, scene.initial_poses(), out_dir + "/initial", opt.fit, &warnings))
        initial.push_back(rel(p, out_dir));
    m["initial"] = initial;
    ordered_json parts = ordered_json::object();
    for (size_t i = 0; i < a.parts.size(); ++i) {
        std::vector<Pose> poses = scene.initial_poses();
        poses[i][0] = poses[i][1] = poses[i][2] = 0;
        const Camera cam = fit_camera(standard_camera(0), Vec3::Zero(), std::max(scene.mesh(i).radius, 1e-3));
        const std::string path = out_dir + "/parts/" + safe_file_name(a.parts[i].id) + ".png";
        write_png(path, r.render(scene.objects(poses, int(i)), cam));
        parts[a.parts[i].id] = rel(path, out_dir);
    }
    m["parts"] = parts;

    // The rollout: given, else the ground truth when there is one.
    RolloutRecord gt;
    const RolloutRecord* rec = rollout;
    if (!rec && a.has_order && !a.order.empty()) {
        bool trajectories = true;
        for (const auto& id : a.order) trajectories = trajectories && a.parts[size_t(a.part_index(id))].has_trajectory;
        if (trajectories) {
            gt.assembly = a.id;
            gt.group = a.id;
            gt.mode = ResponseMode::Plain;
            gt.text = gt_plain_text(a);
            rec = &gt;
        }
    }
    if (!rec) {
        m["rollout"] = {{"source", "none"}, {"note", "no rollout given and no ground-truth trajectories"}};
    } else {
        m["rollout"] = {{"source", rollout ? "file" : "ground truth"}, {"line", rec->line}, {"group", rec->group},
                        {"rollout", rec->rollout}};
        const Execution ex = execute_rollout(a, parse_record(*rec));
        m["rollout"]["format_errors"] = ex.errors;
        ordered_json turns = ordered_json::array();
        for (size_t k = 0; k < ex.moves.size(); ++k) {
            ordered_json views = ordered_json::array();
            for (const auto& p : write_standard_views(r, scene, state_after_move(ex, k),
                                                      fmt::format("{}/turn_{:02d}", out_dir, k + 1), opt.fit, &warnings))
                views.push_back(rel(p, out_dir));
            turns.push_back({{"move", k + 1}, {"turn", ex.moves[k].turn + 1}, {"part", a.parts[size_t(ex.moves[k].part)].id},
                             {"images", views}});
        }
        m["turns"] = turns;
        if (opt.every > 0 && !ex.moves.empty()) m["animation"] = render_animation(r, scene, ex, opt, out_dir);
    }
    for (const auto& w : warnings) spdlog::warn("{}", w);
    m["warnings"] = warnings;
    write_json(out_dir + "/render.json", m);
    return m;
}

}  // namespace cadmate
