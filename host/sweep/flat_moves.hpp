// A batch of executed moves flattened into the arrays the GPU sweep reads (hd_moves.hpp),
// with sweep_move's placed-set rule (sweep_checks_part), plus the CPU twin of the GPU pose
// integration. Host code, built with or without CUDA.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "sweep/hd/hd_moves.hpp"
#include "sweep/sweep.hpp"

namespace cadmate {

struct SweepMoveRef {
    const Assembly* assembly = nullptr;
    const AssemblyGeometry* geometry = nullptr;
    const ExecutedMove* move = nullptr;
};

struct FlatMoves {
    // Unique part geometries of the batch, with a key that names them across batches
    // (assembly id and part index) for the GPU's geometry cache.
    std::vector<std::shared_ptr<const PartGeometry>> geoms;
    std::vector<std::string> geom_keys;
    std::vector<hd::MoveDesc> moves;
    std::vector<hd::OtherDesc> others;
    std::vector<double> actions;  // 6 per action
    // Per input ref: its index in `moves`, or -1 when there is nothing to sweep (no moving
    // geometry, or no other part), or -2 when its dense schedule is too long for the GPU's
    // pose list (the caller sweeps it on the CPU).
    std::vector<int64_t> move_of_ref;
    std::vector<uint64_t> item_base;  // per move: first (pose, other) item
    uint64_t total_poses = 0, total_items = 0;
    // Dense poses and (pose, other) items of the batch, known at flattening time (the GPU
    // splits a batch whose lists would not fit its index types or memory).
    uint64_t planned_poses = 0, planned_items = 0;
};

// Moves whose dense schedule has more poses than this go to the CPU (a hostile action
// like move(1e9, 0, 0) would otherwise ask for 1e11 poses).
constexpr uint32_t kMaxGpuPosesPerMove = 1u << 20;

FlatMoves flatten_moves(const std::vector<SweepMoveRef>& refs, const SweepOptions& opt);

// Fills moves[].first_pose/num_poses, item_base and the totals (host prefix sums over the
// per-move pose counts).
void assign_pose_ranges(FlatMoves& f, const std::vector<uint32_t>& pose_counts);

// CPU twin of the GPU pose integration: counts, ranges and every checked pose.
std::vector<hd::PoseDesc> integrate_poses_cpu(FlatMoves& f, double step);

// The TurnCollision of a move whose first colliding (pose, other) is known.
TurnCollision contact_of(const FlatMoves& f, const std::vector<SweepMoveRef>& refs, size_t ref,
                         const hd::PoseDesc& pose, uint32_t other_slot, double depth);

}  // namespace cadmate
