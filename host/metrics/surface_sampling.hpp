// Deterministic area-weighted surface sampling of part meshes (SPEC 7, issue 4 scope 1).
//
// Every part is sampled on its own, in its part-local frame, from its own random stream
// keyed by (assembly id, part id, seed): the points depend on nothing else (not the thread
// that draws them, not the order parts are visited, not the poses), so every run, thread
// count and device gets the same points. Poses only move the samples afterwards
// (place_points), so a part is sampled once however many candidate poses are scored.
//
// Scheme (docs/metrics.md): triangle i is chosen with probability area_i / total by
// inverting the cumulative areas with one uniform draw, then a uniform point in it by
// (1 - sqrt(u1), sqrt(u1) (1 - u2), sqrt(u1) u2) barycentrics: three draws of the portable
// Rng (core/rng.hpp) per point, all arithmetic in double with correctly rounded operations.
#pragma once

#include <cstdint>
#include <string_view>
#include <vector>

#include "core/mesh.hpp"
#include "core/pose.hpp"
#include "metrics/point_cloud.hpp"

namespace cadmate {

// FNV-1a, 64-bit (offset basis 0xcbf29ce484222325, prime 0x100000001b3), continuing from `h`.
// Spelled out because std::hash differs between standard libraries.
uint64_t fnv1a64(std::string_view bytes, uint64_t h = 0xcbf29ce484222325ull);

// The stream key of one part: mix64(fnv1a64(assembly_id NUL part_id) ^ mix64(seed)).
// The NUL separator keeps ("ab", "c") and ("a", "bc") apart.
uint64_t sample_key(std::string_view assembly_id, std::string_view part_id, uint64_t seed);

// n area-weighted points on the mesh surface, part-local, in double. A mesh whose triangles
// all have zero area is sampled with uniformly chosen triangles (its points lie on the
// degenerate segments). Throws std::invalid_argument for a mesh without triangles or with a
// triangle index out of range.
std::vector<Vec3> sample_surface(const Mesh& mesh, size_t n, uint64_t key);

// Appends the samples placed at `pose` and normalised: ((R x + t) - centre) / side, as float.
void place_points(const std::vector<Vec3>& local, const Pose& pose, const Vec3& centre, double side, Cloud& out);

}  // namespace cadmate
