// Scoring a batch of rollouts (SPEC 4, 6, 9): parse -> execute -> sweep -> score in
// parallel over rollouts, then group advantages over the whole batch.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "data/assembly.hpp"
#include "parse/rollout_reader.hpp"
#include "score/rewards.hpp"

namespace cadmate {

// Sweeps every move of an execution; returns one TurnCollision per Execution::moves entry.
using SweepFunction = std::function<std::vector<TurnCollision>(const Assembly&, const Execution&)>;
// Told the number of executions whose moves are all swept so far (thread-safe callee).
using SweepProgress = std::function<void(size_t executions_swept)>;
// Sweeps the moves of many executions at once: one vector per execution. The engine's
// (sweep/sweep_rollout.hpp, CPU and GPU) sweep each distinct move of the batch once.
using BatchSweepFunction = std::function<std::vector<std::vector<TurnCollision>>(
    const std::vector<const Assembly*>&, const std::vector<const Execution*>&, const SweepProgress& progress)>;

struct CollisionSettings {
    bool on = false;
    double eps = 0.01;
    double step = 0.01;
    std::string collide_with = "placed";  // "placed" | "all"
};

// Where a phased batch's time went (score_batch with batch_sweep and collisions on).
struct BatchTimings {
    double parse_execute_s = 0;  // parse + execute every rollout
    double sweep_s = 0;          // the batch sweep call (geometry, uploads, sweeps, results)
    double score_s = 0;          // rewards of every rollout, then the group advantages
};

struct BatchOptions {
    RewardConfig config;
    CollisionSettings collisions;
    SweepFunction sweep;                        // required when collisions.on (unless batch_sweep)
    // When set (collisions.on), score_batch parses and executes every rollout first, sweeps
    // all their moves in one call, then scores: the engine's shape on both devices.
    BatchSweepFunction batch_sweep;
    int threads = 0;                            // 0 = all hardware threads
    std::function<void(size_t done)> progress;  // called from worker threads (thread-safe callee)
    BatchTimings* timings = nullptr;            // filled by the phased path when set
};

struct RolloutResult {
    bool ok = false;                  // scored (false: bad line, unknown or failed assembly)
    std::string error;                // why not scored
    RolloutScore score;
    std::vector<std::string> errors;  // format errors of the response (scored rollouts)
    double advantage = 0.0;
};

std::vector<RolloutResult> score_batch(const Dataset& dataset, const std::vector<RolloutRecord>& rollouts,
                                       const BatchOptions& options);

// Score one record (no advantage): used by score_batch and the server.
RolloutResult score_record(const Dataset& dataset, const RolloutRecord& record, const BatchOptions& options);

struct BatchSummary {
    size_t rollouts = 0, scored = 0, bad = 0;
    double mean_reward = 0, pass_rate = 0, format_rate = 0, mean_spatial = 0, mean_collision_free = 0;
};
BatchSummary summarize(const std::vector<RolloutResult>& results);

}  // namespace cadmate
