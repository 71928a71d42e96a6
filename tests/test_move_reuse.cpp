// Identical moves swept once per batch (sweep/move_reuse.hpp): the key follows exactly what
// sweep_move reads, and a batch scored by the CPU engine's batch function equals every
// rollout scored alone by the plain per-move sweep, with the reuse count a brute-force
// comparison of the moves expects and progress reported per execution.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <mutex>

#include "rollout_records.hpp"
#include "data/embedded_default.hpp"
#include "execute/execute.hpp"
#include "parse/rollout_reader.hpp"
#include "score/batch.hpp"
#include "sweep/move_reuse.hpp"
#include "sweep/sweep_rollout.hpp"
#include "synth/synth.hpp"

namespace {

using namespace cadmate;

Dataset small_dataset(uint64_t seed, int count, int min_parts, int max_parts) {
    SynthOptions so;
    so.seed = seed;
    so.count = count;
    so.min_parts = min_parts;
    so.max_parts = max_parts;
    so.segments = 8;
    Dataset d;
    d.root = "<test>";
    d.assemblies = synth_dataset(so);
    d.reindex();
    return d;
}

// Brute force: does move b read the same inputs as move a (same assembly)?
bool same_inputs(const ExecutedMove& a, const ExecutedMove& b, const AssemblyGeometry& g) {
    if (a.part != b.part || a.start != b.start || a.actions != b.actions) return false;
    for (size_t j = 0; j < g.size(); ++j) {
        if (int(j) == a.part || !g[j]) continue;
        if (a.placed[j] != b.placed[j]) return false;
        if (a.placed[j] && a.world[j] != b.world[j]) return false;
    }
    return true;
}

// (Keys are compared with EXPECT_TRUE: they are bytes, unreadable in a failure message.)
TEST(MoveReuse, KeyFollowsWhatTheSweepReads) {
    const Dataset d = small_dataset(5, 1, 4, 4);
    const Assembly& a = d.assemblies.front();
    GeometryCache cache;
    const auto g = cache.get(a);
    const auto records = test::records_of(rollouts_around_gt(d, 8, 3));
    const Execution ex = execute_rollout(a, parse_record(records.front()));  // the GT, plain
    ASSERT_GE(ex.moves.size(), 3u);
    const ExecutedMove& mv = ex.moves[1];  // the base and the first part are placed by now
    const std::string key = move_sweep_key(a, *g, mv, false);

    ExecutedMove same = mv;
    same.turn += 7;  // which turn it came from is not read by the sweep
    EXPECT_TRUE(move_sweep_key(a, *g, same, false) == key);

    ExecutedMove start = mv;
    start.start[2] = std::nextafter(start.start[2], 1e9);
    EXPECT_TRUE(move_sweep_key(a, *g, start, false) != key);

    ExecutedMove action = mv;
    action.actions.back()[4] += 1e-12;
    EXPECT_TRUE(move_sweep_key(a, *g, action, false) != key);
    ExecutedMove fewer = mv;
    fewer.actions.pop_back();
    EXPECT_TRUE(move_sweep_key(a, *g, fewer, false) != key);

    // A placed part's pose is read; an unplaced one's only with collide-with all.
    int placed = -1, unplaced = -1;
    for (size_t j = 0; j < a.parts.size(); ++j) {
        if (int(j) == mv.part) continue;
        (mv.placed[j] ? placed : unplaced) = int(j);
    }
    ASSERT_GE(placed, 0);
    ASSERT_GE(unplaced, 0);
    ExecutedMove moved_placed = mv;
    moved_placed.world[placed][0] += 1e-9;
    EXPECT_TRUE(move_sweep_key(a, *g, moved_placed, false) != key);
    ExecutedMove moved_unplaced = mv;
    moved_unplaced.world[unplaced][1] += 0.5;
    EXPECT_TRUE(move_sweep_key(a, *g, moved_unplaced, false) == key);
    EXPECT_TRUE(move_sweep_key(a, *g, moved_unplaced, true) != move_sweep_key(a, *g, mv, true));
    ExecutedMove now_placed = mv;
    now_placed.placed[unplaced] = 1;
    EXPECT_TRUE(move_sweep_key(a, *g, now_placed, false) != key);
    ExecutedMove other_part = mv;
    other_part.part = unplaced;
    EXPECT_TRUE(move_sweep_key(a, *g, other_part, false) != key);
}

TEST(MoveReuse, FirstIdenticalMoveIndexesTheFirstOccurrence) {
    const std::vector<std::string> keys = {"a", "b", "a", std::string("a\0", 2), "b", "c", "a"};
    const std::vector<size_t> expect = {0, 1, 0, 3, 1, 5, 0};
    EXPECT_EQ(first_identical_move(keys), expect);
    EXPECT_TRUE(first_identical_move({}).empty());
}

// The GT-like batch of rollouts_around_gt repeats the GT's moves in most of its 8 kinds.
TEST(MoveReuse, BatchWithReuseEqualsEveryRolloutScoredAlone) {
    const Dataset d = small_dataset(9, 2, 3, 4);
    const auto records = test::records_of(rollouts_around_gt(d, 8, 17));
    GeometryCache cache;
    SweepTotals totals;
    SweepOptions so;
    BatchOptions opt;
    opt.collisions.on = true;
    opt.threads = 2;
    opt.batch_sweep = make_cpu_batch_sweep_function(cache, so, &totals);
    std::mutex mutex;
    std::vector<size_t> reported;
    opt.progress = [&](size_t done) {
        std::lock_guard<std::mutex> lock(mutex);
        reported.push_back(done);
    };
    const auto batch = score_batch(d, records, opt);
    // Every rollout once as its sweeps end (in any order across threads), then all of them.
    ASSERT_FALSE(reported.empty());
    EXPECT_EQ(reported.back(), records.size());
    std::vector<size_t> sorted = reported;
    std::sort(sorted.begin(), sorted.end());
    sorted.pop_back();  // the final report
    for (size_t k = 0; k < sorted.size(); ++k) EXPECT_EQ(sorted[k], k + 1) << "report " << k;

    // Expected reuse: per assembly, moves whose inputs equal an earlier move's (brute force).
    uint64_t moves = 0, duplicates = 0;
    const ExecutedBatch seen = execute_for_sweeps(d, records);
    for (size_t e = 0; e < seen.executions.size(); ++e)
        for (size_t m = 0; m < seen.executions[e].moves.size(); ++m) {
            ++moves;
            const auto g = cache.get(*seen.assemblies[e]);
            bool dup = false;
            for (size_t f = 0; f <= e && !dup; ++f) {
                if (seen.assemblies[f] != seen.assemblies[e]) continue;
                const size_t until = f == e ? m : seen.executions[f].moves.size();
                for (size_t n = 0; n < until && !dup; ++n)
                    dup = same_inputs(seen.executions[f].moves[n], seen.executions[e].moves[m], *g);
            }
            duplicates += dup;
        }
    EXPECT_EQ(totals.sweeps.load(), moves);
    EXPECT_EQ(totals.reused.load(), duplicates);
    EXPECT_GE(duplicates, moves / 3) << "the GT kinds share their moves";

    // Each alone, no memo, against the batch's results.
    GeometryCache alone_cache;
    SweepOptions no_reuse;
    no_reuse.reuse_identical_moves = false;
    BatchOptions alone = opt;
    alone.progress = nullptr;
    alone.batch_sweep = nullptr;
    SweepTotals alone_totals;
    alone.sweep = make_sweep_function(alone_cache, no_reuse, &alone_totals);
    size_t collided = 0;
    for (size_t i = 0; i < records.size(); ++i) {
        const RolloutResult r = score_record(d, records[i], alone);
        ASSERT_EQ(r.ok, batch[i].ok) << "rollout " << i;
        if (!r.ok) continue;
        EXPECT_EQ(r.score.reward, batch[i].score.reward) << "rollout " << i;
        EXPECT_EQ(r.score.collision_free, batch[i].score.collision_free) << "rollout " << i;
        ASSERT_EQ(r.score.parts.size(), batch[i].score.parts.size()) << "rollout " << i;
        for (size_t p = 0; p < r.score.parts.size(); ++p) {
            const PartScore &x = r.score.parts[p], &y = batch[i].score.parts[p];
            ASSERT_EQ(x.collided, y.collided) << "rollout " << i << " part " << x.id;
            collided += x.collided;
            ASSERT_EQ(bool(x.contact), bool(y.contact)) << "rollout " << i << " part " << x.id;
            if (!x.contact) continue;
            EXPECT_EQ(x.contact->action, y.contact->action);
            EXPECT_EQ(x.contact->s, y.contact->s);
            EXPECT_EQ(x.contact->with, y.contact->with);
            EXPECT_EQ(x.contact->depth, y.contact->depth);
        }
    }
    EXPECT_GT(collided, 0u) << "the noisy kinds collide";
    EXPECT_EQ(alone_totals.reused.load(), 0u);
    EXPECT_EQ(alone_totals.sweeps.load(), moves);
    EXPECT_LT(totals.pair_tests.load(), alone_totals.pair_tests.load());
}

// The batch's totals are the work of the moves it swept: with reuse off, every move's
// SweepStats from sweep_move, summed here one by one (chunk tries and proofs included).
TEST(MoveReuse, BatchTotalsSumEverySweptMovesStats) {
    const Dataset d = small_dataset(9, 2, 3, 4);
    const ExecutedBatch b = execute_for_sweeps(d, test::records_of(rollouts_around_gt(d, 8, 17)));
    const auto& assemblies = b.assemblies;
    const auto& executions = b.executions;
    GeometryCache cache;
    SweepOptions so;
    so.reuse_identical_moves = false;
    SweepTotals totals;
    make_cpu_batch_sweep_function(cache, so, &totals)(assemblies, b.pointers(), {});

    SweepStats expect;
    uint64_t moves = 0;
    for (size_t e = 0; e < executions.size(); ++e) {
        const auto g = cache.get(*assemblies[e]);
        for (const ExecutedMove& mv : executions[e].moves) {
            SweepStats one;
            sweep_move(*assemblies[e], *g, mv, so, &one);
            expect.add(one);
            ++moves;
        }
    }
    EXPECT_EQ(totals.sweeps.load(), moves);
    EXPECT_EQ(totals.poses.load(), expect.poses);
    EXPECT_EQ(totals.checked.load(), expect.checked);
    EXPECT_EQ(totals.pair_tests.load(), expect.pair_tests);
    EXPECT_EQ(totals.patches.load(), expect.patches);
    EXPECT_EQ(totals.chunk_tries.load(), expect.chunk_tries);
    EXPECT_EQ(totals.chunks_proven.load(), expect.chunks_proven);
    EXPECT_EQ(totals.shallow_tests.load(), expect.shallow_tests);
    EXPECT_GT(expect.chunk_tries, 0u) << "GT-like moves slide in contact";
    EXPECT_GT(expect.shallow_tests, 0u);
    totals.reset();
    EXPECT_EQ(totals.chunk_tries.load() + totals.chunks_proven.load() + totals.shallow_tests.load(), 0u);
}

}  // namespace
