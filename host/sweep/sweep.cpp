#include "sweep/sweep.hpp"

#include <oneapi/tbb/parallel_for.h>
#include <oneapi/tbb/task_arena.h>

#include <cmath>
#include <unordered_map>

#include "sweep/chunk_certificate.hpp"
#include "sweep/hd/hd_pair_test.hpp"
#include "sweep/hd/hd_pose.hpp"

namespace cadmate {

namespace {
// Chunk lengths in checked poses: doubled after each proof, halved after each failure.
constexpr size_t kFirstChunk = 8, kMinChunk = 2, kMaxChunk = 1024;
}  // namespace

double action_displacement_bound(const Action& a, double radius) {
    return hd::action_displacement_bound(a.data(), radius);
}

std::shared_ptr<const AssemblyGeometry> GeometryCache::get(const Assembly& a) {
    std::shared_ptr<Entry> e;
    {
        std::lock_guard<std::mutex> lock(mutex_);
        auto& slot = entries_[a.id];
        if (!slot) slot = std::make_shared<Entry>();
        e = slot;
    }
    std::call_once(e->once, [&] {
        // Parts sharing a mesh share its geometry; the distinct meshes build in parallel
        // (~20 ms each at 2k triangles: the crossing test, the grid check, the deep points).
        // Isolated: a thread waiting here must not pick up an outer task that asks this
        // cache for the same assembly (a recursive call_once would deadlock).
        std::vector<const Mesh*> meshes;
        std::unordered_map<const Mesh*, size_t> slot_of;
        for (const Part& p : a.parts)
            if (p.mesh && slot_of.emplace(p.mesh.get(), meshes.size()).second) meshes.push_back(p.mesh.get());
        std::vector<std::shared_ptr<const PartGeometry>> built(meshes.size());
        tbb::this_task_arena::isolate([&] {
            tbb::parallel_for(size_t(0), meshes.size(), [&](size_t i) { built[i] = build_part_geometry(*meshes[i]); });
        });
        auto g = std::make_shared<AssemblyGeometry>();
        for (const Part& p : a.parts) g->push_back(p.mesh ? built[slot_of.at(p.mesh.get())] : nullptr);
        e->geometry = std::move(g);
    });
    return e->geometry;
}

double sweep_cost_estimate(const Assembly& a, const AssemblyGeometry& g, const ExecutedMove& mv,
                           const SweepOptions& opt) {
    const PartGeometry* moving = g[mv.part].get();
    if (!moving) return 0;
    double others = 0;
    for (size_t j = 0; j < a.parts.size(); ++j) others += sweep_checks_part(g, mv, j, opt.collide_with_all);
    double poses = 1;
    for (const Action& act : mv.actions) poses += hd::action_steps(action_displacement_bound(act, moving->radius), opt.step);
    return poses * others;
}

TurnCollision sweep_move(const Assembly& a, const AssemblyGeometry& g, const ExecutedMove& mv, const SweepOptions& opt,
                         SweepStats* stats) {
    TurnCollision out;
    SweepStats local;
    const PartGeometry* moving = g[mv.part].get();
    if (!moving) return out;

    // The parts to check against, at their poses when the move starts.
    struct Other {
        int part;
        hd::GeomView geom;
        hd::Rigid T;
        double budget = -1;  // displacement still proven safe; < 0 forces a test
        // Chunk certificates: poses k <= chunk_end of action chunk_action are proven shallow.
        size_t chunk_action = SIZE_MAX, chunk_end = 0;
        size_t chunk_len = kFirstChunk;  // poses the next try covers
        size_t retry_at = 0;             // first pose of the action the next try may start at
        // The last full test cleared it in contact or near it (a clearance skipping fewer than
        // hd::kChunkBelowSteps poses): worth a chunk try.
        bool near_contact = false;
    };
    std::vector<Other> others;
    for (size_t j = 0; j < a.parts.size(); ++j)
        if (sweep_checks_part(g, mv, j, opt.collide_with_all))
            others.push_back({int(j), view(*g[j]), hd::pose_rigid(mv.world[j].data())});

    PairTolerance tol = sweep_tolerance(opt.eps, 0);  // step: set per action below

    // Tests the pairs due at one pose (dense: every pair). The contact is the lowest-index
    // colliding part: a pair skipped here is proven max(P, D) < eps - delta, which dense
    // also reports clear, so both sweeps name the same contact at the same pose.
    const hd::GeomView moving_view = view(*moving);
    // In or near contact (little or no clearance to skip by) the skipping sweep tries to prove
    // the next poses of the action at once: where that holds, the pair's verdict at each of them needs only the
    // broad phase and D's probes (hd::test_pair_shallow_surfaces), the dense verdict bit for bit.
    const bool chunks = !opt.dense && opt.chunk_certificates;
    auto proven_shallow = [&](Other& o, size_t action, size_t k, size_t n, const Pose& from, const Action& act) {
        if (o.chunk_action == action && k <= o.chunk_end) return true;
        if (!chunks || !o.near_contact || k < o.retry_at || k >= n) return false;
        const size_t end = std::min(n, k + o.chunk_len);
        ++local.chunk_tries;
        const ChunkMotion m =
            chunk_motion(o.T, from.data(), act.data(), double(k) / double(n), double(end) / double(n), moving->radius);
        if (surfaces_shallow_over_chunk(moving_view, o.geom, m, opt.eps)) {
            ++local.chunks_proven;
            o.chunk_action = action;
            o.chunk_end = end;
            o.chunk_len = std::min(kMaxChunk, 2 * o.chunk_len);
            return true;
        }
        // Shorter next time; at the shortest, let a few poses pass before trying again.
        o.retry_at = k + (o.chunk_len <= kMinChunk ? kMinChunk * 4 : 1);
        o.chunk_len = std::max(kMinChunk, o.chunk_len / 2);
        return false;
    };
    auto test_pairs = [&](const hd::Rigid& T, size_t action, size_t k, size_t n, const Pose& from, const Action& act) {
        const double s = double(k) / double(n);
        for (Other& o : others) {
            if (!opt.dense && o.budget > 0) continue;
            PairResult r;
            if (proven_shallow(o, action, k, n, from, act)) {
                r = hd::test_pair_shallow_surfaces(moving_view, T, o.geom, o.T, tol);
                ++local.shallow_tests;
            } else {
                r = hd::test_pair(moving_view, T, o.geom, o.T, tol);
                ++local.pair_tests;
                local.patches += r.patches;
                o.near_contact = !r.collide && r.clearance < hd::kChunkBelowSteps * tol.step;
            }
            if (r.collide) {
                out.collided = true;
                out.contact = Contact{action, s, a.parts[o.part].id, r.depth};
                return true;
            }
            o.budget = r.clearance;
        }
        return false;
    };

    Pose start = mv.start;
    bool first_pose = true;
    for (size_t ai = 0; ai < mv.actions.size() && !out.collided; ++ai) {
        const Action& act = mv.actions[ai];
        const double bound = action_displacement_bound(act, moving->radius);
        const size_t n = size_t(hd::action_steps(bound, opt.step));
        const double per_step = bound / double(n);
        tol.step = per_step;  // the same in dense and skipping sweeps: same pair verdicts
        for (Other& o : others) o.retry_at = 0;
        for (size_t k = first_pose ? 0 : 1; k <= n; ++k) {
            ++local.poses;
            const double s = double(k) / double(n);
            if (k > 0)
                for (Other& o : others) o.budget -= per_step;
            bool need = opt.dense || first_pose;
            for (const Other& o : others) need = need || !(o.budget > 0);
            first_pose = false;
            if (!need) continue;
            ++local.checked;
            Pose at;
            hd::lerp_pose(start.data(), act.data(), s, at.data());
            const hd::Rigid T = hd::pose_rigid(at.data());
            const bool hit = test_pairs(T, ai, k, n, start, act);
            if (hit) break;
        }
        start = add(start, act);
    }
    if (stats) stats->add(local);
    return out;
}

}  // namespace cadmate
