// CPU threads that sweep whole moves of a GPU batch while the GPU sweeps the rest
// (GpuSweepTuning::cpu_share, docs/gpu.md "Sharing a batch with the CPU").
//
// Why: the GPU's one-thread-per-test pair test runs a deep contact test far slower than a CPU
// core does, and its rounds test poses a sequential sweep would skip; a move with such tests is
// cheaper swept whole by the CPU engine's own `sweep_move` (sequential skipping, chunk
// certificates that grow), and the CPU's cores are idle while the GPU runs otherwise.
//
// A move (an index into the caller's refs) is claimed at most once, by the GPU handing it over
// (`hand_over`: a test of it passed its deadline) or, with stealing on, by an idle CPU thread
// taking the unclaimed move with the largest sweep_cost_estimate. A free thread takes the
// costliest waiting move, handed over or not yet claimed (longest first: most moves are handed
// over in the GPU's first rounds, and one long move started last would set the batch's tail,
// as in the CPU engine's own batch sweep). A claimed move's result is
// sweep_move's, which equals the GPU's for it (the same dense verdicts), so which processor
// sweeps a move changes the time, never the result. The GPU stops testing the moves in
// `take_new_claims`. Threads are plain std::threads (they wait on a condition variable for
// hand-overs, which TBB tasks must not do), as many as TBB's allowed parallelism (the
// caller's thread, driving the GPU, mostly waits).
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <thread>
#include <vector>

#include "sweep/flat_moves.hpp"

namespace cadmate {

class CpuMovePool {
public:
    // steal: idle threads claim unclaimed moves by descending cost estimate until `gpu_done`.
    // threads: 0 = TBB's allowed parallelism.
    CpuMovePool(const std::vector<SweepMoveRef>& refs, const SweepOptions& opt, bool steal, size_t threads = 0);
    ~CpuMovePool();  // finishes the claimed moves
    CpuMovePool(const CpuMovePool&) = delete;
    CpuMovePool& operator=(const CpuMovePool&) = delete;

    // Claims ref for the CPU; false when it was claimed already.
    bool hand_over(size_t ref);
    // The refs claimed since the last call (by hand_over or stealing), each once.
    std::vector<size_t> take_new_claims();
    // No more stealing: the GPU has resolved every move it still held.
    void gpu_done();
    // Waits until every claimed move is swept (implies gpu_done). Rethrows a sweep's exception.
    void wait();
    // After wait(): whether ref was claimed, and then its result.
    bool claimed(size_t ref) const { return claimed_[ref].load(std::memory_order_acquire) != 0; }
    const TurnCollision& result(size_t ref) const { return results_[ref]; }
    size_t claimed_count() const;
    size_t stolen_count() const { return stolen_.load(); }
    // After wait(): the claimed moves' sweep work (SweepStats summed).
    const SweepStats& work() const { return work_; }

private:
    bool claim(size_t ref);  // true: this caller claimed it
    void run();              // one thread's loop

    const std::vector<SweepMoveRef>& refs_;
    const SweepOptions opt_;
    const bool steal_;
    std::vector<std::atomic<uint8_t>> claimed_;
    std::vector<TurnCollision> results_;
    std::vector<double> cost_;   // sweep_cost_estimate per ref
    std::vector<size_t> order_;  // refs of positive cost by descending cost (stealing)
    std::atomic<size_t> next_steal_{0}, stolen_{0};

    std::mutex mutex_;
    std::condition_variable wake_;
    std::vector<size_t> handed_;    // hand_over's claims not yet taken: a max-heap by cost
    std::vector<size_t> new_claims_;
    bool gpu_done_ = false;
    std::exception_ptr error_;
    SweepStats work_;
    std::vector<std::thread> threads_;
};

}  // namespace cadmate
