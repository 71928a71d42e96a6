// Trajectory sweeps of SPEC 5: check the moving part against the placed parts at poses along
// every action so that no point moves more than `step` between consecutive checked poses
// (end poses included). The default skips poses proven clear by conservative advancement
// (PairResult::clearance); `dense` checks every pose. Both give identical results.
#pragma once

#include <memory>
#include <mutex>
#include <string>
#include <unordered_map>
#include <vector>

#include "data/assembly.hpp"
#include "execute/execute.hpp"
#include "score/rewards.hpp"
#include "sweep/pair_test.hpp"

namespace cadmate {

struct SweepOptions {
    double eps = 0.01;
    double step = 0.01;
    bool dense = false;
    // Skipping sweep only: prove runs of contact poses at once (sweep/chunk_certificate.hpp).
    bool chunk_certificates = true;
    bool collide_with_all = false;  // SPEC 4 option: unplaced parts at their current (initial) poses too
    // Batch sweeps only (sweep/move_reuse.hpp): a move identical to one already swept in the
    // batch takes its result instead of a sweep of its own (same results either way).
    bool reuse_identical_moves = true;
};

struct SweepStats {
    uint64_t poses = 0;    // poses on the dense schedule
    uint64_t checked = 0;  // poses actually tested
    uint64_t pair_tests = 0;  // full pair tests
    uint64_t patches = 0;
    uint64_t chunk_tries = 0, chunks_proven = 0;
    uint64_t shallow_tests = 0;  // pair verdicts at poses a chunk certificate covers (broad phase and D only)
    void add(const SweepStats& o) {
        poses += o.poses;
        checked += o.checked;
        pair_tests += o.pair_tests;
        patches += o.patches;
        chunk_tries += o.chunk_tries;
        chunks_proven += o.chunks_proven;
        shallow_tests += o.shallow_tests;
    }
};

using AssemblyGeometry = std::vector<std::shared_ptr<const PartGeometry>>;  // parallel to Assembly::parts

// Geometry per assembly id, built on first use; safe to share across threads.
class GeometryCache {
public:
    std::shared_ptr<const AssemblyGeometry> get(const Assembly& a);

private:
    struct Entry {
        std::once_flag once;
        std::shared_ptr<const AssemblyGeometry> geometry;
    };
    std::mutex mutex_;
    std::unordered_map<std::string, std::shared_ptr<Entry>> entries_;
};

// SPEC 4's placed-set rule, the one place it is written: whether a sweep of `mv` checks part
// j (not the moving part, with geometry, and placed when the move starts, or any part with
// collide-with all). sweep_move, the GPU's flattening, the identical-move key and the
// scheduler's cost estimate all ask this.
inline bool sweep_checks_part(const AssemblyGeometry& g, const ExecutedMove& mv, size_t j, bool collide_with_all) {
    return int(j) != mv.part && j < g.size() && g[j] && (collide_with_all || (j < mv.placed.size() && mv.placed[j]));
}

// Sweeps one executed move.
TurnCollision sweep_move(const Assembly& a, const AssemblyGeometry& g, const ExecutedMove& move,
                         const SweepOptions& opt, SweepStats* stats = nullptr);

// A move's work for scheduling: its dense poses times the parts it is checked against (what
// sweep_move loops over; contacts make the true cost vary around it).
double sweep_cost_estimate(const Assembly& a, const AssemblyGeometry& g, const ExecutedMove& move,
                           const SweepOptions& opt);

// Largest displacement of any point of a part with bounding radius `radius` along action
// `a` (for s in [0, 1]): |dt| + (|drx| + |dry| + |drz|) * radius.
double action_displacement_bound(const Action& a, double radius);

}  // namespace cadmate
