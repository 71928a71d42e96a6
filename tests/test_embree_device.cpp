// The Embree device leaves the process's parallelism alone (core/embree_device.hpp): a BVH
// build and a scene commit must not cap TBB (Embree's "threads=1" did, for good, so every
// later parallel loop ran on one thread), and builds stay single-threaded and repeatable.
#include <gtest/gtest.h>

#include <oneapi/tbb/global_control.h>
#include <oneapi/tbb/info.h>
#include <oneapi/tbb/parallel_for.h>

#include <atomic>
#include <cstring>
#include <chrono>
#include <mutex>
#include <set>
#include <thread>

#include "core/embree_device.hpp"
#include "mesh_builders.hpp"
#include "sweep/bvh.hpp"

namespace {

using namespace cadmate;

size_t threads_seen_by_a_parallel_loop() {
    std::mutex mutex;
    std::set<std::thread::id> ids;
    tbb::parallel_for(0, 16, [&](int) {
        std::this_thread::sleep_for(std::chrono::milliseconds(20));  // long enough for a worker to join
        std::lock_guard<std::mutex> lock(mutex);
        ids.insert(std::this_thread::get_id());
    });
    return ids.size();
}

TEST(EmbreeDevice, BuildsDoNotCapTheProcessParallelism) {
    const int cores = tbb::info::default_concurrency();
    const Mesh mesh = test_meshes::cylinder(0.3, 1.0, 48, test_meshes::Polygon::Inscribed);
    const Bvh first = build_bvh(mesh, 4);
    EXPECT_EQ(size_t(tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism)),
              size_t(cores))
        << "a global_control caps TBB after a BVH build";
    if (cores < 2) GTEST_SKIP() << "one hardware thread: nothing more to see";
    EXPECT_GE(threads_seen_by_a_parallel_loop(), 2u);
    // Builds from many threads at once give the tree a lone build gives.
    std::atomic<int> differ{0};
    tbb::parallel_for(0, 8, [&](int) {
        const Bvh again = build_bvh(mesh, 4);
        bool same = again.nodes.size() == first.nodes.size() && again.prims == first.prims;
        for (size_t i = 0; same && i < again.nodes.size(); ++i)
            same = std::memcmp(&again.nodes[i], &first.nodes[i], sizeof(first.nodes[i])) == 0;
        differ += !same;
    });
    EXPECT_EQ(differ.load(), 0);
}

}  // namespace
