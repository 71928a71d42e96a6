#include "sweep/cpu_move_pool.hpp"

#include <oneapi/tbb/global_control.h>

#include <algorithm>
#include <numeric>

namespace cadmate {

CpuMovePool::CpuMovePool(const std::vector<SweepMoveRef>& refs, const SweepOptions& opt, bool steal, size_t threads)
    : refs_(refs), opt_(opt), steal_(steal), claimed_(refs.size()), results_(refs.size()) {
    for (auto& c : claimed_) c.store(0, std::memory_order_relaxed);
    if (steal_) {
        // Greedy longest-first, as the CPU engine's own batch sweep orders its moves.
        std::vector<double> cost(refs.size());
        for (size_t r = 0; r < refs.size(); ++r)
            cost[r] = sweep_cost_estimate(*refs[r].assembly, *refs[r].geometry, *refs[r].move, opt);
        for (size_t r = 0; r < refs.size(); ++r)
            if (cost[r] > 0) order_.push_back(r);
        std::stable_sort(order_.begin(), order_.end(), [&](size_t x, size_t y) { return cost[x] > cost[y]; });
    }
    if (threads == 0) {
        const size_t allowed = tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism);
        threads = std::max<size_t>(1, allowed > 1 ? allowed - 1 : 1);
    }
    threads_.reserve(threads);
    for (size_t t = 0; t < threads; ++t) threads_.emplace_back([this] { run(); });
}

CpuMovePool::~CpuMovePool() {
    gpu_done();
    for (std::thread& t : threads_)
        if (t.joinable()) t.join();
}

bool CpuMovePool::claim(size_t ref) { return claimed_[ref].exchange(1, std::memory_order_acq_rel) == 0; }

bool CpuMovePool::hand_over(size_t ref) {
    if (ref >= refs_.size() || !claim(ref)) return false;
    {
        std::lock_guard<std::mutex> lock(mutex_);
        handed_.push_back(ref);
        new_claims_.push_back(ref);
    }
    wake_.notify_one();
    return true;
}

std::vector<size_t> CpuMovePool::take_new_claims() {
    std::lock_guard<std::mutex> lock(mutex_);
    std::vector<size_t> out;
    out.swap(new_claims_);
    return out;
}

void CpuMovePool::gpu_done() {
    {
        std::lock_guard<std::mutex> lock(mutex_);
        gpu_done_ = true;
    }
    wake_.notify_all();
}

void CpuMovePool::wait() {
    gpu_done();
    for (std::thread& t : threads_)
        if (t.joinable()) t.join();
    if (error_) std::rethrow_exception(error_);
}

size_t CpuMovePool::claimed_count() const {
    size_t n = 0;
    for (const auto& c : claimed_) n += c.load(std::memory_order_acquire) != 0;
    return n;
}

void CpuMovePool::run() {
    for (;;) {
        size_t ref = SIZE_MAX;
        {
            std::unique_lock<std::mutex> lock(mutex_);
            const auto can_steal = [&] { return steal_ && !gpu_done_ && next_steal_.load() < order_.size(); };
            wake_.wait(lock, [&] { return !handed_.empty() || gpu_done_ || can_steal(); });
            if (!handed_.empty()) {
                ref = handed_.front();
                handed_.pop_front();
            } else if (!can_steal()) {
                return;  // the GPU is done and nothing handed over is left
            }
        }
        if (ref == SIZE_MAX) {  // steal the costliest unclaimed move
            const size_t q = next_steal_.fetch_add(1);
            if (q >= order_.size() || !claim(order_[q])) continue;
            ref = order_[q];
            ++stolen_;
            std::lock_guard<std::mutex> lock(mutex_);
            new_claims_.push_back(ref);
        }
        try {
            const SweepMoveRef& m = refs_[ref];
            results_[ref] = sweep_move(*m.assembly, *m.geometry, *m.move, opt_);
        } catch (...) {
            std::lock_guard<std::mutex> lock(mutex_);
            if (!error_) error_ = std::current_exception();
        }
    }
}

}  // namespace cadmate
