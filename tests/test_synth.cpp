// `cadmate synth` against independent expectations: closed-form volumes, edge topology,
// winding-number probes, brute-force hole containment, ray casts along the slide-out
// direction, and the A.2 / half-space conditions recomputed from the written poses.
#include <gtest/gtest.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <map>
#include <set>

#include "core/mesh.hpp"
#include "core/pose.hpp"
#include "synth/assemble.hpp"
#include "synth/compose.hpp"
#include "synth/detail.hpp"
#include "synth/planar.hpp"
#include "synth/rng.hpp"
#include "synth/synth.hpp"

using namespace cadmate;

namespace {

constexpr int kCorpus = 300;

// The corpus most tests look at: 300 assemblies of one seed, default options.
const std::vector<SynthDetail>& corpus() {
    static const std::vector<SynthDetail> c = [] {
        SynthOptions o;
        o.seed = 20240607;
        std::vector<SynthDetail> v(kCorpus);
        tbb::parallel_for(0, kCorpus, [&](int i) { v[size_t(i)] = synth_assembly_detail(o, i); });
        return v;
    }();
    return c;
}

std::vector<Vec3> world_vertices(const Part& p, const Pose& pose) {
    const RigidTransform T = pose_transform(pose);
    std::vector<Vec3> out;
    for (const auto& v : p.mesh->vertices) out.push_back(T.apply(v.cast<double>()));
    return out;
}

Aabb box_of(const std::vector<Vec3>& pts) {
    Aabb b;
    for (const auto& p : pts) b.extend(p);
    return b;
}

// Generalised winding number of a closed mesh at q (sum of signed solid angles / 4 pi).
double winding(const std::vector<Vec3>& v, const Mesh& m, const Vec3& q) {
    double w = 0;
    for (const auto& t : m.triangles) {
        const Vec3 a = v[t[0]] - q, b = v[t[1]] - q, c = v[t[2]] - q;
        const double la = a.norm(), lb = b.norm(), lc = c.norm();
        const double num = a.dot(b.cross(c));
        const double den = la * lb * lc + a.dot(b) * lc + b.dot(c) * la + c.dot(a) * lb;
        w += 2 * std::atan2(num, den);
    }
    return w / (4 * M_PI);
}

// Area of a regular n-gon: vertex radius R.
double ngon_area(double R, int n) { return 0.5 * n * R * R * std::sin(2 * M_PI / n); }
double ngon_area_for(double r, int n, bool circumscribed) {
    return ngon_area(circumscribed ? r / std::cos(M_PI / n) : r, n);
}

// Closed-form canonical volume, or -1 where the family has none (gear: bounds only).
double closed_form_volume(const SynthPartInfo& info) {
    const auto& d = info.description;
    if (!d.cells.empty()) {
        double v = 0;
        for (const auto& c : d.cells) {
            v += c[0] * c[1] * c[2];
            if (c[3] > 0) v -= c[4] * c[3] * c[3] * std::tan(M_PI / c[4]) * c[2];  // circumscribed: n r^2 tan(pi/n)
        }
        return v;
    }
    if (!d.profile.empty()) {
        // Profiles are made of axial and radial segments: the solid is a stack of prisms;
        // each axial segment adds (or, going down, removes) its polygon area times its length.
        double v = 0;
        const size_t n = d.profile.size();
        const size_t segs = d.profile_closed ? n : n - 1;
        for (size_t i = 0; i < segs; ++i) {
            const auto& a = d.profile[i];
            const auto& b = d.profile[(i + 1) % n];
            if (a[0] == b[0] && a[0] > 0) {
                EXPECT_EQ(a[2], b[2]);
                v += ngon_area_for(a[0], d.profile_n, a[2] > 0) * (b[1] - a[1]);
            } else {
                EXPECT_EQ(a[1], b[1]) << "profile segment neither axial nor radial";
            }
        }
        return v;
    }
    if (info.family == "flange") {
        const auto& p = d.params;
        const double face = ngon_area_for(p.at("r_outer"), int(p.at("n_outer")), false) -
                            ngon_area_for(p.at("r_bore"), int(p.at("n_bore")), true) -
                            p.at("bolts") * ngon_area_for(p.at("r_bolt"), int(p.at("n_bolt")), true);
        return face * p.at("thickness");
    }
    return -1;
}

}  // namespace

// ---- building blocks -----------------------------------------------------------------------

TEST(SynthRng, StreamsAreReproducibleAndDistinct) {
    synth::Rng a = synth::Rng::stream(5, 7, 1), b = synth::Rng::stream(5, 7, 1), c = synth::Rng::stream(5, 8, 1);
    bool differ = false;
    for (int i = 0; i < 100; ++i) {
        const uint64_t x = a.next(), y = b.next(), z = c.next();
        EXPECT_EQ(x, y);
        differ |= x != z;
    }
    EXPECT_TRUE(differ);
}

TEST(SynthRng, IntegersCoverTheRangeUniformly) {
    synth::Rng r(123);
    std::vector<int> hist(7, 0);
    const int n = 70000;
    for (int i = 0; i < n; ++i) {
        const int k = r.integer(-3, 3);
        ASSERT_GE(k, -3);
        ASSERT_LE(k, 3);
        hist[size_t(k + 3)]++;
    }
    for (int h : hist) EXPECT_NEAR(h, n / 7.0, 5 * std::sqrt(n / 7.0));  // 5 sigma
    double mean = 0;
    for (int i = 0; i < n; ++i) {
        const double u = r.uniform(2.0, 4.0);
        ASSERT_GE(u, 2.0);
        ASSERT_LT(u, 4.0);
        mean += u / n;
    }
    EXPECT_NEAR(mean, 3.0, 5 * (2.0 / std::sqrt(12.0)) / std::sqrt(double(n)));
}

TEST(SynthPlanar, QuarterTurnVerticesAreExact) {
    for (int n : {8, 12, 40}) {
        EXPECT_EQ(synth::unit_circle_point(n / 4, n), synth::V2(0, 1));
        EXPECT_EQ(synth::unit_circle_point(n / 2, n), synth::V2(-1, 0));
        EXPECT_EQ(synth::unit_circle_point(3 * n / 4, n), synth::V2(0, -1));
    }
}

TEST(SynthPlanar, RectangleCellRingTilesTheAnnulus) {
    // Cells of several aspect ratios with the largest holes allowed: every triangle is
    // counter-clockwise and the areas add up to rectangle minus hole polygon, which (with
    // the edge pairing) means the ring is covered exactly once.
    for (int n : {8, 12, 16, 40, 64})
        for (double aspect : {1.0, 1.7, 0.6})
            for (double fill : {0.3, 0.9}) {
                const double w = 2.0 * aspect, h = 2.0;
                const synth::V2 c(0.5 * w + 0.3, 0.5 * h - 0.2);
                const double rho = fill * 0.5 * std::min(w, h);
                std::vector<synth::V2> pts = {{0.3, -0.2}, {w + 0.3, -0.2}, {w + 0.3, h - 0.2}, {0.3, h - 0.2}};
                std::vector<uint32_t> outer = {0, 1, 2, 3}, inner;
                for (int k = 0; k < n; ++k) {
                    inner.push_back(uint32_t(pts.size()));
                    pts.push_back(c + rho * synth::unit_circle_point(k, n));
                }
                const auto tris = synth::triangulate_ring(pts, outer, inner, c);
                EXPECT_EQ(tris.size(), size_t(n + 4));
                double area = 0;
                for (const auto& t : tris) {
                    const double a2 = synth::orient2d(pts[t[0]], pts[t[1]], pts[t[2]]);
                    EXPECT_GT(a2, 0);
                    area += 0.5 * a2;
                }
                EXPECT_NEAR(area, w * h - ngon_area(rho, n), 1e-12);
            }
}

// Every family at several tessellations, in its canonical frame: closed, consistently
// oriented, and each triangle faces outward (a point just off its centroid along the
// normal is outside, just behind it inside), which also rules out folded faces.
TEST(SynthFamilies, EveryTriangleFacesOutward) {
    SynthOptions o;
    o.seed = 99;
    std::map<std::string, int> probed;
    for (int i = 0; i < 60; ++i) {
        const int seg = i % 3 == 0 ? 8 : (i % 3 == 1 ? 13 : 32);
        o.segments = seg;
        const SynthDetail d = synth_assembly_detail(o, i);
        for (size_t p = 0; p < d.assembly.parts.size(); ++p) {
            const std::string& fam = d.parts[p].family;
            if (probed[fam] >= 6) continue;
            probed[fam]++;
            const Mesh& m = *d.assembly.parts[p].mesh;
            std::vector<Vec3> v;
            for (const auto& x : m.vertices) v.push_back(x.cast<double>());
            const size_t stride = std::max<size_t>(1, m.triangles.size() / 150);
            for (size_t t = 0; t < m.triangles.size(); t += stride) {
                const auto& tr = m.triangles[t];
                const Vec3 a = v[tr[0]], b = v[tr[1]], c = v[tr[2]];
                const Vec3 nrm = (b - a).cross(c - a);
                ASSERT_GT(nrm.norm(), 0) << fam;
                const Vec3 cen = (a + b + c) / 3.0;
                const double delta = 2e-4;
                EXPECT_LT(winding(v, m, cen + delta * nrm.normalized()), 0.5) << d.assembly.id << " " << fam << " tri " << t;
                EXPECT_GT(winding(v, m, cen - delta * nrm.normalized()), 0.5) << d.assembly.id << " " << fam << " tri " << t;
            }
        }
    }
    EXPECT_GE(probed.size(), 9u);
}

// Every template builds 2..15 parts exactly, at the lowest tessellation too.
TEST(SynthTemplates, EveryTemplateReachesEveryPartCount) {
    for (int which = 0; which < int(synth::template_names().size()); ++which)
        for (int n = 2; n <= 15; ++n)
            for (uint64_t s = 0; s < 4; ++s) {
                synth::Rng rng = synth::Rng::stream(s, uint64_t(n), uint64_t(which));
                const synth::Plan plan = synth::plan_template(which, rng, n);
                ASSERT_EQ(plan.parts.size(), size_t(n));
                ASSERT_EQ(plan.order.size(), size_t(n - 1));
                const auto w = synth::assemble(plan, std::vector<int>(size_t(n), 8), Mat3::Identity());
                for (const auto& part : w.parts) {
                    const MeshTopology t = mesh_topology(part.mesh);
                    ASSERT_TRUE(t.open_edges == 0 && t.nonmanifold_edges == 0 && t.misoriented_edges == 0)
                        << synth::template_names()[size_t(which)] << " n=" << n;
                }
            }
}

// ---- determinism -----------------------------------------------------------------------------

static void expect_same(const Assembly& a, const Assembly& b) {
    ASSERT_EQ(a.id, b.id);
    ASSERT_EQ(a.base, b.base);
    ASSERT_EQ(a.order, b.order);
    ASSERT_EQ(a.parts.size(), b.parts.size());
    for (size_t i = 0; i < a.parts.size(); ++i) {
        const Part &p = a.parts[i], &q = b.parts[i];
        ASSERT_EQ(p.id, q.id);
        ASSERT_EQ(p.mesh_path, q.mesh_path);
        ASSERT_EQ(p.mesh->vertices.size(), q.mesh->vertices.size());
        ASSERT_EQ(0, std::memcmp(p.mesh->vertices.data(), q.mesh->vertices.data(), p.mesh->vertices.size() * sizeof(Eigen::Vector3f)));
        ASSERT_EQ(p.mesh->triangles, q.mesh->triangles);
        ASSERT_EQ(0, std::memcmp(p.initial_pose.data(), q.initial_pose.data(), sizeof(Pose)));
        ASSERT_EQ(0, std::memcmp(p.final_pose.data(), q.final_pose.data(), sizeof(Pose)));
        ASSERT_EQ(p.trajectory.size(), q.trajectory.size());
        for (size_t k = 0; k < p.trajectory.size(); ++k)
            ASSERT_EQ(0, std::memcmp(p.trajectory[k].data(), q.trajectory[k].data(), sizeof(Action)));
    }
}

TEST(SynthDeterminism, SameSeedSameBytesWhateverTheCount) {
    SynthOptions o;
    o.seed = 7;
    o.count = 12;
    const auto big = synth_dataset(o);
    o.count = 4;
    const auto small = synth_dataset(o);
    ASSERT_EQ(big.size(), 12u);
    ASSERT_EQ(small.size(), 4u);
    for (size_t i = 0; i < small.size(); ++i) expect_same(big[i], small[i]);
    expect_same(big[9], synth_assembly(o, 9));
    expect_same(synth_assembly(o, 3), synth_assembly(o, 3));
}

TEST(SynthDeterminism, DifferentSeedsDiffer) {
    SynthOptions a, b;
    a.seed = 1;
    b.seed = 2;
    int differing = 0;
    for (int i = 0; i < 5; ++i) {
        const Assembly x = synth_assembly(a, i), y = synth_assembly(b, i);
        differing += x.parts.size() != y.parts.size() ||
                     std::memcmp(x.parts[0].final_pose.data(), y.parts[0].final_pose.data(), sizeof(Pose)) != 0;
    }
    EXPECT_EQ(differing, 5);
}

// ---- the corpus ------------------------------------------------------------------------------

TEST(SynthCorpus, PartsAreClosedWithClosedFormVolumes) {
    std::map<std::string, int> families, templates, checked;
    for (const auto& d : corpus()) {
        templates[d.template_name]++;
        for (size_t i = 0; i < d.assembly.parts.size(); ++i) {
            const Part& p = d.assembly.parts[i];
            const SynthPartInfo& info = d.parts[i];
            families[info.family]++;
            const MeshTopology t = mesh_topology(*p.mesh);
            ASSERT_EQ(t.open_edges, 0u) << d.assembly.id << " " << p.id;
            ASSERT_EQ(t.nonmanifold_edges, 0u) << d.assembly.id << " " << p.id;
            ASSERT_EQ(t.misoriented_edges, 0u) << d.assembly.id << " " << p.id;
            // Welded: no two vertices share a position; no triangle collapsed.
            std::vector<std::array<float, 3>> pos;
            for (const auto& v : p.mesh->vertices) pos.push_back({v.x(), v.y(), v.z()});
            std::sort(pos.begin(), pos.end());
            ASSERT_EQ(std::adjacent_find(pos.begin(), pos.end()), pos.end()) << d.assembly.id << " " << p.id;
            for (const auto& tr : p.mesh->triangles) {
                const Vec3 a = p.mesh->vertices[tr[0]].cast<double>(), b = p.mesh->vertices[tr[1]].cast<double>(),
                           c = p.mesh->vertices[tr[2]].cast<double>();
                ASSERT_GT((b - a).cross(c - a).norm(), 1e-12) << d.assembly.id << " " << p.id;
            }
            const double vol = mesh_signed_volume(*p.mesh);
            ASSERT_GT(vol, 0) << d.assembly.id << " " << p.id;
            const double k3 = std::pow(info.scale, 3);
            const double expect = closed_form_volume(info);
            if (expect > 0) {
                EXPECT_NEAR(vol, expect * k3, 1e-4 * expect * k3 + 1e-7) << d.assembly.id << " " << p.id << " " << info.family;
                checked[info.family]++;
            } else {
                ASSERT_EQ(info.family, "gear");
                const auto& g = info.description.params;
                const int nb = int(g.at("n_bore"));
                const double bore = ngon_area_for(g.at("r_bore"), nb, true);
                const double h = g.at("thickness");
                EXPECT_GT(vol, (ngon_area(g.at("r_root"), nb) - bore) * h * k3);
                EXPECT_LT(vol, (M_PI * g.at("r_tip") * g.at("r_tip") - bore) * h * k3);
            }
        }
    }
    for (const char* f : {"plate", "bracket", "frame", "slat", "pin", "rod", "tube", "gear", "flange"})
        EXPECT_GT(families[f], 0) << f;
    for (const auto& t : synth::template_names()) EXPECT_GT(templates[t], 10) << t;
    for (const char* f : {"plate", "bracket", "frame", "slat", "pin", "rod", "tube", "flange"})
        EXPECT_GT(checked[f], 0) << f;
}

TEST(SynthCorpus, PartCountsIdsAndOrder) {
    std::set<size_t> counts;
    std::set<std::string> bases;
    for (const auto& d : corpus()) {
        const Assembly& a = d.assembly;
        counts.insert(a.parts.size());
        ASSERT_GE(a.parts.size(), 2u);
        ASSERT_LE(a.parts.size(), 15u);
        bases.insert(a.base);
        for (size_t i = 0; i < a.parts.size(); ++i) {
            EXPECT_EQ(a.parts[i].id, "Part_" + std::to_string(i));
            EXPECT_EQ(a.parts[i].mesh_path, "parts/Part_" + std::to_string(i) + ".obj");
        }
        ASSERT_TRUE(a.has_order);
        std::multiset<std::string> listed(a.order.begin(), a.order.end()), movable;
        for (const auto& p : a.parts)
            if (p.id != a.base) movable.insert(p.id);
        EXPECT_EQ(listed, movable) << a.id;
        EXPECT_EQ(std::set<std::string>(a.order.begin(), a.order.end()).size(), a.order.size());
        const Part& base = a.parts[size_t(a.base_index())];
        EXPECT_TRUE(base.trajectory.empty());
        EXPECT_EQ(base.initial_pose, base.final_pose);
    }
    EXPECT_TRUE(counts.count(2) && counts.count(15));
    EXPECT_GT(bases.size(), 5u);  // the base is not always Part_0
}

TEST(SynthCorpus, NormalisedAndRecentred) {
    for (const auto& d : corpus()) {
        Aabb all;
        for (const Part& p : d.assembly.parts) {
            const Aabb local = mesh_bounds(*p.mesh);
            EXPECT_LE(local.centre().norm(), 1e-9) << d.assembly.id << " " << p.id;
            all.extend(box_of(world_vertices(p, p.final_pose)));
            for (int k = 3; k < 6; ++k) EXPECT_EQ(p.final_pose[size_t(k)], 0.0);
        }
        EXPECT_NEAR(all.size().maxCoeff(), 10.0, 1e-9) << d.assembly.id;
        EXPECT_LE(all.centre().norm(), 1e-9) << d.assembly.id;
    }
}

TEST(SynthCorpus, TrajectoriesEndAtFinalPoses) {
    int rotated = 0, movable = 0;
    for (const auto& d : corpus())
        for (size_t i = 0; i < d.assembly.parts.size(); ++i) {
            const Part& p = d.assembly.parts[i];
            ASSERT_TRUE(p.has_trajectory);
            Pose end = p.initial_pose;
            for (const Action& s : p.trajectory) end = add(end, s);
            for (int k = 0; k < 6; ++k) EXPECT_NEAR(end[size_t(k)], p.final_pose[size_t(k)], 1e-9);
            if (p.id == d.assembly.base) continue;
            ++movable;
            ASSERT_EQ(p.trajectory.size(), 2u);
            const bool rot = p.initial_pose[3] != 0 || p.initial_pose[4] != 0 || p.initial_pose[5] != 0;
            rotated += rot;
            if (!rot)
                for (int k = 3; k < 6; ++k) EXPECT_EQ(p.trajectory[0][size_t(k)], 0.0);
        }
    EXPECT_GT(rotated, movable / 5);  // ~30% of parts start rotated
    EXPECT_LT(rotated, movable / 2);
}

// Insertion = pure translation along -v; v is a unit vector; v differs between
// assemblies (not everything axis-aligned).
TEST(SynthCorpus, InsertionIsAPureSlideAlongV) {
    int off_axis = 0;
    for (const auto& d : corpus())
        for (size_t i = 0; i < d.assembly.parts.size(); ++i) {
            const Part& p = d.assembly.parts[i];
            if (p.id == d.assembly.base) continue;
            const Vec3 v = d.parts[i].insertion;
            EXPECT_NEAR(v.norm(), 1.0, 1e-12);
            const Action& ins = p.trajectory[1];
            for (int k = 3; k < 6; ++k) EXPECT_EQ(ins[size_t(k)], 0.0);
            const Vec3 t(ins[0], ins[1], ins[2]);
            EXPECT_LT(t.dot(v), 0);
            EXPECT_LE(t.cross(v).norm(), 1e-9 * (1 + t.norm())) << d.assembly.id << " " << p.id;
            off_axis += std::abs(v.x()) > 0.05 && std::abs(v.y()) > 0.05;
        }
    EXPECT_GT(off_axis, 100);
}

// Half-space argument: on the approach segment the part's bounding sphere stays beyond
// the placed set (base + earlier parts at final poses) along v, plus margin 0.2.
TEST(SynthCorpus, ApproachStaysBeyondThePlacedSet) {
    for (const auto& d : corpus()) {
        const Assembly& a = d.assembly;
        std::vector<int> placed = {a.base_index()};
        for (const auto& id : a.order) {
            const int i = a.part_index(id);
            const Part& p = a.parts[size_t(i)];
            const Vec3 v = d.parts[size_t(i)].insertion;
            double h = -1e300;
            for (int q : placed)
                for (const auto& x : world_vertices(a.parts[size_t(q)], a.parts[size_t(q)].final_pose)) h = std::max(h, x.dot(v));
            double r = 0;
            for (const auto& x : p.mesh->vertices) r = std::max(r, x.cast<double>().norm());
            const Pose pre = add(p.initial_pose, p.trajectory[0]);
            for (const Pose& q : {p.initial_pose, pre})
                EXPECT_GT(Vec3(q[0], q[1], q[2]).dot(v) - r, h + 0.2 - 1e-9) << a.id << " " << id;
            for (int k = 0; k < 6; ++k) EXPECT_NEAR(pre[size_t(k)], d.parts[size_t(i)].pre_insertion[size_t(k)], 1e-12);
            // The part's vertices at the initial pose are inside the sphere (radius check).
            for (const auto& x : world_vertices(p, p.initial_pose))
                EXPECT_LE((x - Vec3(p.initial_pose[0], p.initial_pose[1], p.initial_pose[2])).norm(), r + 1e-9);
            placed.push_back(i);
        }
    }
}

// A.2 criterion between every pair of initial poses (the base at its final pose), and
// between each part and the aggregate of what was initialised before it.
TEST(SynthCorpus, InitialPosesSatisfyTheProjectionCriterion) {
    auto criterion = [](const std::vector<Vec3>& A, const std::vector<Vec3>& B) {
        const Vec3 cA = box_of(A).centre(), cB = box_of(B).centre();
        const double dist = (cA - cB).norm();
        const Vec3 d = (cA - cB) / dist;
        auto len = [&](const std::vector<Vec3>& X) {
            double lo = 1e300, hi = -1e300;
            for (const auto& x : X) {
                lo = std::min(lo, x.dot(d));
                hi = std::max(hi, x.dot(d));
            }
            return hi - lo;
        };
        return dist > 0.55 * (len(A) + len(B));
    };
    for (const auto& d : corpus()) {
        const Assembly& a = d.assembly;
        std::vector<std::vector<Vec3>> init;
        for (const auto& p : a.parts) init.push_back(world_vertices(p, p.initial_pose));
        for (size_t i = 0; i < init.size(); ++i)
            for (size_t j = i + 1; j < init.size(); ++j) EXPECT_TRUE(criterion(init[i], init[j])) << a.id << " " << i << "," << j;
        std::vector<Vec3> g = init[size_t(a.base_index())];
        for (const auto& id : a.order) {
            const auto& A = init[size_t(a.part_index(id))];
            EXPECT_TRUE(criterion(A, g)) << a.id << " " << id;
            g.insert(g.end(), A.begin(), A.end());
        }
    }
}

// Tight fits never penetrate: cut the peg (at its final pose) by planes across the hole
// at 5%, 50% and 95% of the stretch where peg and hole overlap; every point where a peg edge crosses a plane lies
// inside the hole's polygon, and the cut reaches the nominal radius (the fit is tight).
TEST(SynthCorpus, PegsStayInsideTheirHolePolygons) {
    int fits = 0;
    for (size_t n = 0; n < 80; ++n) {
        const SynthDetail& d = corpus()[n];
        for (const auto& f : d.fits) {
            const Part& peg = d.assembly.parts[size_t(f.peg)];
            const Vec3 w = f.axis.cross(f.u);
            const double R = f.r / std::cos(M_PI / f.n);
            std::vector<Eigen::Vector2d> poly;
            for (int k = 0; k < f.n; ++k) poly.emplace_back(R * std::cos(2 * M_PI * k / f.n), R * std::sin(2 * M_PI * k / f.n));
            const auto pts = world_vertices(peg, peg.final_pose);
            double lo = 0, hi = f.length, smin = 1e300, smax = -1e300;  // overlap of peg and hole spans
            for (const auto& x : pts) {
                smin = std::min(smin, (x - f.start).dot(f.axis));
                smax = std::max(smax, (x - f.start).dot(f.axis));
            }
            lo = std::max(lo, smin);
            hi = std::min(hi, smax);
            ASSERT_GT(hi - lo, 1e-3) << d.assembly.id << " peg " << peg.id << " does not enter its hole";
            for (double frac : {0.05, 0.5, 0.95}) {
                const double plane = lo + frac * (hi - lo);
                int cuts = 0;
                double reach = 0;
                for (const auto& t : peg.mesh->triangles)
                    for (int e = 0; e < 3; ++e) {
                        const Vec3 a = pts[t[size_t(e)]] - f.start, b = pts[t[size_t((e + 1) % 3)]] - f.start;
                        const double sa = a.dot(f.axis) - plane, sb = b.dot(f.axis) - plane;
                        if ((sa < 0) == (sb < 0)) continue;
                        const Vec3 x = a + (sa / (sa - sb)) * (b - a);
                        const Eigen::Vector2d q(x.dot(f.u), x.dot(w));
                        ++cuts;
                        reach = std::max(reach, q.norm());
                        for (int k = 0; k < f.n; ++k) {
                            const Eigen::Vector2d p0 = poly[size_t(k)], p1 = poly[size_t((k + 1) % f.n)];
                            const Eigen::Vector2d u = (p1 - p0).normalized();
                            const double inside = u.x() * (q.y() - p0.y()) - u.y() * (q.x() - p0.x());
                            ASSERT_GE(inside, -1e-5) << d.assembly.id << " peg " << peg.id << " hole of Part_" << f.hole;
                        }
                    }
                ASSERT_GT(cuts, 0) << d.assembly.id << " peg " << peg.id << " does not cross its hole";
                EXPECT_NEAR(reach, f.r, 1e-5) << d.assembly.id << " peg " << peg.id;
            }
            ++fits;
        }
    }
    EXPECT_GT(fits, 200);
}

// The ground-truth order by ray casting: a part leaving along +v from its final pose
// must not pass through the base or an earlier part. For points just inside B (face
// centroids pushed in by eps/2), the ray toward -v must miss A; for points just inside
// A, the ray toward +v must miss B. Flush contacts and tight fits pass (the samples sit
// eps/2 away from the shared surface); a part blocked by an earlier one fails.
namespace {
bool ray_hits(const std::vector<Vec3>& v, const Mesh& m, const Aabb& box, const Vec3& o, const Vec3& dir) {
    // Slab test against the box first.
    double t0 = 0, t1 = 1e300;
    for (int k = 0; k < 3; ++k) {
        if (std::abs(dir[k]) < 1e-300) {
            if (o[k] < box.lo[k] || o[k] > box.hi[k]) return false;
            continue;
        }
        double a = (box.lo[k] - o[k]) / dir[k], b = (box.hi[k] - o[k]) / dir[k];
        if (a > b) std::swap(a, b);
        t0 = std::max(t0, a);
        t1 = std::min(t1, b);
        if (t0 > t1) return false;
    }
    for (const auto& t : m.triangles) {
        const Vec3 a = v[t[0]], e1 = v[t[1]] - a, e2 = v[t[2]] - a;
        const Vec3 p = dir.cross(e2);
        const double det = e1.dot(p);
        if (std::abs(det) < 1e-14) continue;
        const Vec3 s = o - a;
        const double u = s.dot(p) / det;
        if (u < 1e-9 || u > 1 - 1e-9) continue;
        const Vec3 q = s.cross(e1);
        const double w = dir.dot(q) / det;
        if (w < 1e-9 || u + w > 1 - 1e-9) continue;
        if (e2.dot(q) / det > 1e-9) return true;
    }
    return false;
}
std::vector<Vec3> inner_samples(const std::vector<Vec3>& v, const Mesh& m, double depth) {
    std::vector<Vec3> out;
    for (const auto& t : m.triangles) {
        const Vec3 n = (v[t[1]] - v[t[0]]).cross(v[t[2]] - v[t[0]]);
        if (n.norm() < 1e-12) continue;
        out.push_back((v[t[0]] + v[t[1]] + v[t[2]]) / 3.0 - depth * n.normalized());
    }
    return out;
}
}  // namespace

// "" when every part of `order` slides out along +v past the base and the parts before
// it (at final poses), else which part is blocked by which.
std::string slide_out_blocker(const SynthDetail& d, const std::vector<std::string>& order) {
    const Assembly& a = d.assembly;
    std::vector<std::vector<Vec3>> fin;
    std::vector<Aabb> box;
    for (const auto& p : a.parts) {
        fin.push_back(world_vertices(p, p.final_pose));
        box.push_back(box_of(fin.back()));
    }
    std::vector<int> placed = {a.base_index()};
    for (const auto& id : order) {
        const int i = a.part_index(id);
        const Vec3 v = d.parts[size_t(i)].insertion;
        const auto a_in = inner_samples(fin[size_t(i)], *a.parts[size_t(i)].mesh, 0.005);
        for (int q : placed) {
            bool hit = false;
            for (const auto& x : inner_samples(fin[size_t(q)], *a.parts[size_t(q)].mesh, 0.005))
                if ((hit = ray_hits(fin[size_t(i)], *a.parts[size_t(i)].mesh, box[size_t(i)], x, -v))) break;
            for (size_t k = 0; !hit && k < a_in.size(); ++k)
                hit = ray_hits(fin[size_t(q)], *a.parts[size_t(q)].mesh, box[size_t(q)], a_in[k], v);
            if (hit) return a.id + " " + id + " (" + d.parts[size_t(i)].role + ") blocked by Part_" + std::to_string(q);
        }
        placed.push_back(i);
    }
    return "";
}

TEST(SynthCorpus, GroundTruthPartsSlideOutPastThePlacedSet) {
    std::map<std::string, int> per_template;
    int controls = 0;
    for (const auto& d : corpus()) {
        if (per_template[d.template_name]++ >= 8) continue;
        EXPECT_EQ(slide_out_blocker(d, d.assembly.order), "");
        // Negative control: with a cover plate and a headed pin, the reversed order makes
        // the cover leave through the pin heads, and the check must see it.
        bool cover = false, head = false;
        for (const auto& p : d.parts) {
            cover |= p.role == "cover plate";
            head |= p.role == "headed pin";
        }
        if (cover && head && controls < 3) {
            ++controls;
            const std::vector<std::string> reversed(d.assembly.order.rbegin(), d.assembly.order.rend());
            EXPECT_NE(slide_out_blocker(d, reversed), "") << d.assembly.id;
        }
    }
    EXPECT_GT(controls, 0);
}

// ---- options -----------------------------------------------------------------------------------

TEST(SynthOptionsTest, TriangleBudgetCapsEachAssembly) {
    SynthOptions o;
    o.seed = 5;
    o.triangle_budget = 3000;
    SynthOptions plain = o;
    plain.triangle_budget = 0;
    int reduced = 0;
    for (int i = 0; i < 40; ++i) {
        const SynthDetail d = synth_assembly_detail(o, i);
        const Assembly full = synth_assembly(plain, i);
        ASSERT_EQ(d.assembly.parts.size(), full.parts.size());  // same assembly, coarser meshes
        size_t tris = 0, tris_full = 0;
        bool at_floor = true;
        for (size_t p = 0; p < d.assembly.parts.size(); ++p) {
            tris += d.assembly.parts[p].mesh->triangles.size();
            tris_full += full.parts[p].mesh->triangles.size();
            at_floor &= d.parts[p].segments == 8;
        }
        EXPECT_TRUE(tris <= 3000 || at_floor) << d.assembly.id << " " << tris;
        reduced += tris < tris_full;
        if (tris_full <= 3000) EXPECT_EQ(tris, tris_full);
    }
    EXPECT_GT(reduced, 5);
}

TEST(SynthOptionsTest, PartTrianglesTargetsCurvedParts) {
    SynthOptions o;
    o.seed = 8;
    o.part_triangles = 2000;
    std::vector<double> ratios;
    for (int i = 0; i < 12; ++i) {
        const SynthDetail d = synth_assembly_detail(o, i);
        for (size_t p = 0; p < d.assembly.parts.size(); ++p) {
            const std::string& f = d.parts[p].family;
            if (f == "pin" || f == "rod" || f == "tube" || f == "gear" || f == "flange" || f == "slat")
                ratios.push_back(double(d.assembly.parts[p].mesh->triangles.size()) / 2000.0);
        }
    }
    ASSERT_GT(ratios.size(), 20u);
    for (double r : ratios) {
        EXPECT_GT(r, 0.85);
        EXPECT_LT(r, 1.15);
    }
}

TEST(SynthOptionsTest, MeshExtensionAndBadOptions) {
    SynthOptions o;
    o.mesh_ext = "ply";
    const Assembly a = synth_assembly(o, 0);
    EXPECT_EQ(a.parts[0].mesh_path, "parts/Part_0.ply");
    EXPECT_EQ(a.id, "synth-0-000000");
    SynthOptions bad = o;
    bad.segments = 7;
    EXPECT_THROW(synth_assembly(bad, 0), std::invalid_argument);
    bad = o;
    bad.min_parts = 9;
    bad.max_parts = 3;
    EXPECT_THROW(synth_assembly(bad, 0), std::invalid_argument);
    bad = o;
    bad.mesh_ext = "fbx";
    EXPECT_THROW(synth_dataset(bad), std::invalid_argument);
    o.min_parts = o.max_parts = 15;
    for (int i = 0; i < 6; ++i) EXPECT_EQ(synth_assembly(o, i).parts.size(), 15u);
}
