// The CPU move pool (sweep/cpu_move_pool.hpp) that sweeps whole moves beside the GPU: every
// claimed move's result is sweep_move's, a move is claimed once however often it is handed
// over, each claim is reported once to the GPU side, stealing takes the costliest moves first
// and stops once the GPU is done, and a move handed over after that is still swept. Runs on
// the CPU alone (the GPU side is only a caller of hand_over / take_new_claims).
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <numeric>
#include <set>
#include <thread>

#include "sweep/cpu_move_pool.hpp"
#include "sweep_batch.hpp"

using namespace cadmate;

namespace {

using test::expect_same;

TurnCollision reference(const SweepMoveRef& r, const SweepOptions& opt) {
    return sweep_move(*r.assembly, *r.geometry, *r.move, opt);
}

}  // namespace

TEST(CpuMovePool, HandedOverMovesAreSweptOnceWithSweepMovesResults) {
    test::Batch b;
    test::make_batch(b, test::small_synthetic(31, 6), 3, 5);
    ASSERT_GE(b.refs.size(), 8u);
    const SweepOptions opt;
    CpuMovePool pool(b.refs, opt, /*steal=*/false, /*threads=*/3);
    const std::vector<size_t> handed = {0, 3, b.refs.size() - 1, 5};
    for (size_t r : handed) EXPECT_TRUE(pool.hand_over(r));
    EXPECT_FALSE(pool.hand_over(3));                // claimed already
    EXPECT_FALSE(pool.hand_over(b.refs.size()));    // no such move
    std::vector<size_t> claims = pool.take_new_claims();
    EXPECT_EQ(std::multiset<size_t>(claims.begin(), claims.end()), std::multiset<size_t>(handed.begin(), handed.end()));
    EXPECT_TRUE(pool.take_new_claims().empty());  // each claim reported once
    pool.gpu_done();
    EXPECT_TRUE(pool.hand_over(7));  // after the GPU's end still swept
    pool.wait();
    EXPECT_EQ(pool.claimed_count(), handed.size() + 1);
    EXPECT_EQ(pool.stolen_count(), 0u);
    size_t collided = 0;
    for (size_t r = 0; r < b.refs.size(); ++r) {
        const bool want = std::find(handed.begin(), handed.end(), r) != handed.end() || r == 7;
        EXPECT_EQ(pool.claimed(r), want) << "ref " << r;
        if (!want) continue;
        const TurnCollision c = reference(b.refs[r], opt);
        collided += c.collided;
        expect_same(c, pool.result(r), r);
    }
    EXPECT_GT(collided, 0u);  // a comparison of empty results would prove little
}

// With one thread and no GPU end, stealing claims every costed move in descending
// sweep_cost_estimate order (the CPU engine's longest-first), skipping handed-over ones.
TEST(CpuMovePool, StealingTakesTheCostliestMovesFirstUntilTheGpuIsDone) {
    test::Batch b;
    test::make_batch(b, test::small_synthetic(32, 5), 3, 6);
    const SweepOptions opt;
    std::vector<double> cost(b.refs.size());
    std::vector<size_t> costed;
    for (size_t r = 0; r < b.refs.size(); ++r) {
        cost[r] = sweep_cost_estimate(*b.refs[r].assembly, *b.refs[r].geometry, *b.refs[r].move, opt);
        if (cost[r] > 0) costed.push_back(r);
    }
    ASSERT_GE(costed.size(), 6u);
    CpuMovePool pool(b.refs, opt, /*steal=*/true, /*threads=*/1);
    std::vector<size_t> claims;
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::minutes(5);
    while (pool.claimed_count() < costed.size() && std::chrono::steady_clock::now() < deadline) {
        for (size_t r : pool.take_new_claims()) claims.push_back(r);
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    pool.wait();
    for (size_t r : pool.take_new_claims()) claims.push_back(r);
    ASSERT_EQ(claims.size(), costed.size());
    EXPECT_EQ(pool.stolen_count(), costed.size());
    for (size_t k = 1; k < claims.size(); ++k) EXPECT_GE(cost[claims[k - 1]], cost[claims[k]]) << "claim " << k;
    EXPECT_EQ(std::set<size_t>(claims.begin(), claims.end()), std::set<size_t>(costed.begin(), costed.end()));
    for (size_t r : costed) expect_same(reference(b.refs[r], opt), pool.result(r), r);

    // Once the GPU is done, a thread claims at most the one move it was taking as it heard.
    CpuMovePool done(b.refs, opt, /*steal=*/true, /*threads=*/2);
    done.gpu_done();
    const size_t before = done.stolen_count();
    done.wait();
    EXPECT_LE(done.stolen_count(), before + 2);
}
