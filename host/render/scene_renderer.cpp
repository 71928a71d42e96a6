// Fixed-function OpenGL (compatibility profile) on OSMesa: client-side vertex arrays, one
// light fixed to the camera, polygon offset so edges lying on faces win the depth test.
#include "render/scene_renderer.hpp"

#include <GL/gl.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "render/gl_context.hpp"

namespace cadmate {
namespace {

Mat4 model_matrix(const RigidTransform& T) {
    Mat4 m = Mat4::Identity();
    m.block<3, 3>(0, 0) = T.R;
    m.block<3, 1>(0, 3) = T.t;
    return m;
}

// Clip planes hugging the scene's bounding spheres, for depth precision; objects behind
// the eye are clipped (a part can sit behind SPEC 8's camera in a spread-out initial state).
void clip_planes(const std::vector<SceneObject>& objects, const Camera& cam, double& n, double& f) {
    double lo = 1e300, hi = -1e300;
    for (const SceneObject& o : objects) {
        if (!o.mesh) continue;
        const Vec3 c = o.pose.apply(o.mesh->box.empty() ? Vec3::Zero() : o.mesh->box.centre());
        const double r = o.mesh->box.empty() ? 0.0 : 0.5 * o.mesh->box.size().norm();
        const double d = cam.view_depth(c);
        lo = std::min(lo, d - r);
        hi = std::max(hi, d + r);
    }
    if (!(hi > 0)) {  // nothing in front of the camera
        n = 1, f = 2;
        return;
    }
    f = hi * 1.01 + 1e-3;
    n = std::max(lo * 0.99, f * 1e-4);
}

void draw_lines(const std::vector<float>& lines) {
    if (lines.empty()) return;
    glVertexPointer(3, GL_FLOAT, 0, lines.data());
    glDrawArrays(GL_LINES, 0, GLsizei(lines.size() / 3));
}

}  // namespace

SceneRenderer::SceneRenderer(const RenderOptions& options) : opt_(options) {
    if (opt_.size < 1 || opt_.size > 8192) throw std::runtime_error("render size must be 1..8192 pixels");
    // The GL buffer is (size * supersample)^2 RGBA: capped at 8192^2 (256 MiB) by lowering
    // the supersampling of very large images (options() reports what is used).
    opt_.supersample = std::clamp(opt_.supersample, 1, 8);
    while (opt_.supersample > 1 && opt_.size * opt_.supersample > 8192) --opt_.supersample;
    const int w = opt_.size * opt_.supersample;
    gl_ = std::make_unique<GlContext>(w, w);
}

SceneRenderer::~SceneRenderer() = default;

Image SceneRenderer::render(const std::vector<SceneObject>& objects, const Camera& cam, const Markers* markers) {
    const int W = opt_.size * opt_.supersample;
    gl_->make_current(W, W);
    glViewport(0, 0, W, W);
    glClearColor(kBackground.r / 255.f, kBackground.g / 255.f, kBackground.b / 255.f, 1.f);
    glClearDepth(1.0);
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);

    double n, f;
    clip_planes(objects, cam, n, f);
    const Mat4 P = cam.projection_matrix(W, W, n, f);
    const Mat4 V = cam.view_matrix();
    glMatrixMode(GL_PROJECTION);
    glLoadMatrixd(P.data());
    glMatrixMode(GL_MODELVIEW);
    glLoadIdentity();

    // Headlight: a directional light fixed to the camera, a little above and left of the
    // view axis so the faces of a box seen corner-on get different shades.
    const float ambient = 0.35f, diffuse = 0.65f;
    const Eigen::Vector3f ldir = Eigen::Vector3f(-0.25f, 0.35f, 1.0f).normalized();
    const GLfloat light_pos[4] = {ldir.x(), ldir.y(), ldir.z(), 0.0f};
    const GLfloat light_amb[4] = {ambient, ambient, ambient, 1};
    const GLfloat light_dif[4] = {diffuse, diffuse, diffuse, 1};
    const GLfloat zero[4] = {0, 0, 0, 1};
    glLightfv(GL_LIGHT0, GL_POSITION, light_pos);  // in eye space: modelview is the identity here
    glLightfv(GL_LIGHT0, GL_AMBIENT, light_amb);
    glLightfv(GL_LIGHT0, GL_DIFFUSE, light_dif);
    glLightfv(GL_LIGHT0, GL_SPECULAR, zero);
    glLightModelfv(GL_LIGHT_MODEL_AMBIENT, zero);
    glLightModeli(GL_LIGHT_MODEL_TWO_SIDE, GL_TRUE);  // open and misoriented meshes shade too
    glEnable(GL_LIGHT0);
    glColorMaterial(GL_FRONT_AND_BACK, GL_AMBIENT_AND_DIFFUSE);
    glEnable(GL_COLOR_MATERIAL);
    glEnable(GL_NORMALIZE);
    glShadeModel(GL_SMOOTH);
    glDisable(GL_CULL_FACE);
    glDisable(GL_DITHER);  // dithering would make the bytes depend on more than the scene
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LEQUAL);
    glEnableClientState(GL_VERTEX_ARRAY);

    // Faces.
    glEnable(GL_LIGHTING);
    glEnable(GL_POLYGON_OFFSET_FILL);
    glPolygonOffset(1.0f, 1.0f);
    glEnableClientState(GL_NORMAL_ARRAY);
    std::vector<uint8_t> colours;
    for (const SceneObject& o : objects) {
        if (!o.mesh || o.mesh->triangles() == 0) continue;
        const Mat4 MV = V * model_matrix(o.pose);
        glLoadMatrixd(MV.data());
        glVertexPointer(3, GL_FLOAT, 0, o.mesh->positions.data());
        glNormalPointer(GL_FLOAT, 0, o.mesh->normals.data());
        const bool masked = o.red && o.red->size() == o.mesh->triangles();
        if (masked) {
            colours.resize(o.mesh->triangles() * 9);
            for (size_t t = 0; t < o.mesh->triangles(); ++t) {
                const Rgb c = (*o.red)[t] ? kContactRed : o.colour;
                for (int k = 0; k < 3; ++k) {
                    colours[t * 9 + k * 3 + 0] = c.r;
                    colours[t * 9 + k * 3 + 1] = c.g;
                    colours[t * 9 + k * 3 + 2] = c.b;
                }
            }
            glEnableClientState(GL_COLOR_ARRAY);
            glColorPointer(3, GL_UNSIGNED_BYTE, 0, colours.data());
        } else {
            glColor3ub(o.colour.r, o.colour.g, o.colour.b);
        }
        glDrawArrays(GL_TRIANGLES, 0, GLsizei(o.mesh->triangles() * 3));
        if (masked) glDisableClientState(GL_COLOR_ARRAY);
    }
    glDisableClientState(GL_NORMAL_ARRAY);
    glDisable(GL_POLYGON_OFFSET_FILL);
    glDisable(GL_LIGHTING);

    // Edges: depth-tested against the faces but not written, so they never hide each other.
    glDepthMask(GL_FALSE);
    glLineWidth(float(std::max(1.0, opt_.edge_px * opt_.supersample)));
    std::vector<float> lines;
    if (opt_.hidden_edges) {
        // Only where a face is in front: GL_GREATER passes behind the stored depth.
        glDepthFunc(GL_GREATER);
        glColor3ub(kHiddenEdge.r, kHiddenEdge.g, kHiddenEdge.b);
        for (const SceneObject& o : objects) {
            if (!o.mesh) continue;
            glLoadMatrixd((V * model_matrix(o.pose)).eval().data());
            draw_lines(o.mesh->feature_lines);
        }
        glDepthFunc(GL_LEQUAL);
    }
    glColor3ub(kVisibleEdge.r, kVisibleEdge.g, kVisibleEdge.b);
    for (const SceneObject& o : objects) {
        if (!o.mesh) continue;
        glLoadMatrixd((V * model_matrix(o.pose)).eval().data());
        draw_lines(o.mesh->feature_lines);
        if (opt_.silhouettes) {
            lines.clear();
            append_silhouettes(*o.mesh, o.pose.R.transpose() * (cam.eye - o.pose.t), lines);
            draw_lines(lines);
        }
    }
    glDepthMask(GL_TRUE);

    if (markers && !markers->points.empty()) {
        glLoadMatrixd(V.data());
        glDisable(GL_DEPTH_TEST);
        glPointSize(float(std::max(1.0, markers->size_px * opt_.supersample)));
        glColor3ub(markers->colour.r, markers->colour.g, markers->colour.b);
        std::vector<double> pts;
        pts.reserve(markers->points.size() * 3);
        for (const Vec3& p : markers->points) pts.insert(pts.end(), {p.x(), p.y(), p.z()});
        glVertexPointer(3, GL_DOUBLE, 0, pts.data());
        glDrawArrays(GL_POINTS, 0, GLsizei(markers->points.size()));
        glEnable(GL_DEPTH_TEST);
    }
    glDisableClientState(GL_VERTEX_ARRAY);

    const std::vector<uint8_t> rgba = gl_->read_rgba();
    return downsample(rgba, W, W, opt_.supersample);
}

Image downsample(const std::vector<uint8_t>& rgba, int width, int height, int k) {
    Image out(width / k, height / k);
    const int n = k * k;
    for (int y = 0; y < out.height; ++y)
        for (int x = 0; x < out.width; ++x) {
            int sum[3] = {0, 0, 0};
            for (int dy = 0; dy < k; ++dy) {
                const uint8_t* row = rgba.data() + (size_t(y * k + dy) * size_t(width) + size_t(x * k)) * 4;
                for (int dx = 0; dx < k; ++dx)
                    for (int c = 0; c < 3; ++c) sum[c] += row[dx * 4 + c];
            }
            out.set(x, y, Rgb{uint8_t((sum[0] + n / 2) / n), uint8_t((sum[1] + n / 2) / n), uint8_t((sum[2] + n / 2) / n)});
        }
    return out;
}

}  // namespace cadmate
