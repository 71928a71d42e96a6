// Perspective look-at cameras: SPEC 8's standard viewpoints (azimuth 45, 135, 315 degrees,
// 32 units from the z axis, 15 up, looking at the origin, up +z, 39.6 degree field of view),
// the orbit candidates of the reference view, and a fitted variant for framing a bounding
// sphere. The field of view spans the image's larger side (Blender's "auto" sensor fit;
// images here are square, so it is both the horizontal and the vertical angle).
#pragma once

#include <Eigen/Core>
#include <array>

#include "core/pose.hpp"

namespace cadmate {

using Mat4 = Eigen::Matrix4d;

struct Camera {
    Vec3 eye = Vec3(32, 0, 15);
    Vec3 target = Vec3::Zero();
    Vec3 up = Vec3::UnitZ();
    double fov_deg = 39.6;

    // World -> camera (OpenGL convention: camera looks down -z, x right, y up).
    Mat4 view_matrix() const;
    // OpenGL projection for a width x height image with the given clip planes.
    Mat4 projection_matrix(int width, int height, double near_plane, double far_plane) const;
    // Distance along the viewing direction (positive in front of the camera).
    double view_depth(const Vec3& p) const;
};

// A world point in pixel coordinates: x right and y down from the image's top-left corner,
// pixel (i, j) covering [i, i+1) x [j, j+1). `depth` is the distance along the view axis;
// `in_front` is false for points at or behind the eye (x, y are then meaningless).
struct Projected {
    double x = 0, y = 0, depth = 0;
    bool in_front = false;
};
Projected project(const Camera& c, const Vec3& p, int width, int height);

// SPEC 8 numbers.
constexpr double kStandardRadius = 32.0;  // distance from the z axis
constexpr double kStandardHeight = 15.0;
constexpr double kStandardFovDeg = 39.6;
constexpr std::array<double, 3> kStandardAzimuthsDeg = {45.0, 135.0, 315.0};

// Camera at (r cos az, r sin az, h) looking at the origin, up +z.
Camera orbit_camera(double azimuth_rad, double radius = kStandardRadius, double height = kStandardHeight);
// Standard viewpoint i (0, 1, 2 -> azimuth 45, 135, 315 degrees).
Camera standard_camera(int i);
// Same viewing direction as `c`, looking at `centre`, moved along that direction until a
// sphere of `radius` around `centre` fits the field of view with `margin` (fraction of
// the half-angle left free). Used where SPEC 8's fixed distance would lose parts.
Camera fit_camera(const Camera& c, const Vec3& centre, double radius, double margin = 0.08);

}  // namespace cadmate
