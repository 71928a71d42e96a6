#include "sweep/cpu_move_pool.hpp"

#include <oneapi/tbb/global_control.h>

#include <algorithm>

namespace cadmate {

CpuMovePool::CpuMovePool(const std::vector<SweepMoveRef>& refs, const SweepOptions& opt, bool steal, size_t threads)
    : refs_(refs), opt_(opt), steal_(steal), claimed_(refs.size()), results_(refs.size()), cost_(refs.size()) {
    for (auto& c : claimed_) c.store(0, std::memory_order_relaxed);
    for (size_t r = 0; r < refs.size(); ++r)
        cost_[r] = sweep_cost_estimate(*refs[r].assembly, *refs[r].geometry, *refs[r].move, opt);
    if (steal_) {
        for (size_t r = 0; r < refs.size(); ++r)
            if (cost_[r] > 0) order_.push_back(r);
        std::stable_sort(order_.begin(), order_.end(), [&](size_t x, size_t y) { return cost_[x] > cost_[y]; });
    }
    if (threads == 0) {
        // All of them: the caller's thread only launches kernels and waits, and after the GPU's
        // rounds (seconds, on issue 5's batches) the rest of the batch is CPU work alone.
        const size_t allowed = tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism);
        threads = std::max<size_t>(1, allowed);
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
        std::push_heap(handed_.begin(), handed_.end(), [&](size_t x, size_t y) { return cost_[x] < cost_[y]; });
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
    const auto cheaper = [&](size_t x, size_t y) { return cost_[x] < cost_[y]; };
    for (;;) {
        size_t ref = SIZE_MAX;
        {
            std::unique_lock<std::mutex> lock(mutex_);
            // Stealing's next candidate, past those claimed already (hand-overs).
            const auto next_unclaimed = [&] {
                size_t q = next_steal_.load();
                while (q < order_.size() && claimed(order_[q])) q = ++next_steal_;
                return q;
            };
            const auto can_steal = [&] { return steal_ && !gpu_done_ && next_unclaimed() < order_.size(); };
            wake_.wait(lock, [&] { return !handed_.empty() || gpu_done_ || can_steal(); });
            const bool steal = can_steal();
            if (!handed_.empty() && (!steal || cost_[handed_.front()] >= cost_[order_[next_steal_.load()]])) {
                std::pop_heap(handed_.begin(), handed_.end(), cheaper);
                ref = handed_.back();
                handed_.pop_back();
            } else if (steal) {  // the costliest unclaimed move (its claim may still lose a race)
                const size_t q = next_steal_++;
                if (q >= order_.size() || !claim(order_[q])) continue;
                ref = order_[q];
                ++stolen_;
                new_claims_.push_back(ref);
            } else {
                return;  // the GPU is done and nothing handed over is left
            }
        }
        try {
            const SweepMoveRef& m = refs_[ref];
            SweepStats stats;
            results_[ref] = sweep_move(*m.assembly, *m.geometry, *m.move, opt_, &stats);
            std::lock_guard<std::mutex> lock(mutex_);
            work_.add(stats);
        } catch (...) {
            std::lock_guard<std::mutex> lock(mutex_);
            if (!error_) error_ = std::current_exception();
        }
    }
}

}  // namespace cadmate
