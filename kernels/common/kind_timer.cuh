// GPU time by kind of work on one stream, for the models' profiles (GEMM / attention /
// other): an event recorded after each kernel group, tagged with the group's kind; collect()
// waits for the last one and adds every interval to the kind of the group it closes.
// Events are created on first use and reused; the destructor frees them.
#pragma once

#include <cuda_runtime.h>

#include <array>
#include <cstddef>
#include <vector>

#include "kernels/common/cuda_check.cuh"

namespace cadmate::gpu {

class KindTimer {
public:
    enum Kind { kGemm = 0, kAttention = 1, kOther = 2 };
    using Totals = std::array<double, 3>;  // milliseconds by Kind

    KindTimer() = default;
    KindTimer(const KindTimer&) = delete;
    KindTimer& operator=(const KindTimer&) = delete;
    ~KindTimer() {
        for (cudaEvent_t e : events_) cudaEventDestroy(e);
    }

    // Closes the kernel group enqueued since the previous mark (the first mark is the start).
    void mark(cudaStream_t stream, int kind) {
        if (kinds_.size() + 1 > events_.size()) {
            cudaEvent_t e;
            CADMATE_CUDA_CHECK(cudaEventCreate(&e));
            events_.push_back(e);
        }
        CADMATE_CUDA_CHECK(cudaEventRecord(events_[kinds_.size()], stream));
        kinds_.push_back(kind);
    }

    // Adds the recorded groups' times to `ms` and forgets them; false (nothing added) when
    // fewer than two marks were recorded.
    bool collect(Totals& ms) {
        if (kinds_.size() < 2) return false;
        CADMATE_CUDA_CHECK(cudaEventSynchronize(events_[kinds_.size() - 1]));
        for (std::size_t i = 1; i < kinds_.size(); ++i) {
            float t = 0;
            CADMATE_CUDA_CHECK(cudaEventElapsedTime(&t, events_[i - 1], events_[i]));
            ms[static_cast<std::size_t>(kinds_[i])] += t;
        }
        kinds_.clear();
        return true;
    }

    // collect() into a profile with gemm_ms / attention_ms / other_ms fields.
    template <class Profile>
    bool add_to(Profile& p) {
        Totals ms{};
        if (!collect(ms)) return false;
        p.gemm_ms += ms[kGemm], p.attention_ms += ms[kAttention], p.other_ms += ms[kOther];
        return true;
    }

    // Drops a half-recorded profile (a failed call), so the next call's marks do not pair
    // with its events.
    void clear() { kinds_.clear(); }

private:
    std::vector<cudaEvent_t> events_;
    std::vector<int> kinds_;
};

}  // namespace cadmate::gpu
