// `cadmate bench` (issue 6): the run protocol (median of repeats, warm-up left out), the
// dense pose schedule against its closed form, the --dump-poses file on a straight move
// whose verdicts follow from the geometry, the JSON shape, and bad flags as usage errors.
#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "benchmark/bench_options.hpp"
#include "benchmark/dense_poses.hpp"
#include "benchmark/run_stats.hpp"
#include "cli_runner.hpp"
#include "data/dataset_io.hpp"
#include "test_assemblies.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

cadmate::test::CliRun run_cli(const std::string& args) { return cadmate::test::run_cli(args, "cadmate-bench-test"); }

fs::path temp_dir(const std::string& name) {
    const fs::path d = fs::temp_directory_path() / ("cadmate-bench-" + name + "-" + std::to_string(::getpid()));
    fs::remove_all(d);
    fs::create_directories(d);
    return d;
}

// Small sizes: the tests check shapes and counts, never speed.
// eps 0.1 makes the sweeps ten times shorter than the default.
const std::string kSmall =
    "--rollouts 8 --parts 2-3 --triangles 100 --eps 0.1 --repeats 3 --warmup 0 --threads 2 --points 64";

}  // namespace

TEST(BenchStats, MedianOfOddAndEvenCounts) {
    EXPECT_DOUBLE_EQ(cadmate::bench::median({5, 1, 3}), 3);
    EXPECT_DOUBLE_EQ(cadmate::bench::median({4, 1, 3, 2}), 2.5);  // mean of the middle two
    EXPECT_DOUBLE_EQ(cadmate::bench::median({7}), 7);
    EXPECT_DOUBLE_EQ(cadmate::bench::median({9, 9, 1, 100, 2}), 9);  // an outlier does not move it
    EXPECT_THROW(cadmate::bench::median({}), std::invalid_argument);
}

TEST(BenchStats, WarmupRunsAreNotRecorded) {
    int calls = 0;
    // Each run "takes" its call number: the recorded ones are calls 3, 4, 5.
    const cadmate::bench::Timing t = cadmate::bench::run_repeats(2, 3, [&] { return double(++calls); });
    EXPECT_EQ(calls, 5);
    ASSERT_EQ(t.runs_s, (std::vector<double>{3, 4, 5}));
    EXPECT_EQ(t.warmup, 2);
    EXPECT_DOUBLE_EQ(t.median_s(), 4);
    EXPECT_DOUBLE_EQ(t.min_s(), 3);
    EXPECT_DOUBLE_EQ(t.max_s(), 5);
}

TEST(BenchOptions, PartsRangeParsing) {
    EXPECT_EQ(cadmate::bench::parse_parts_range("2-6"), std::make_pair(2, 6));
    EXPECT_THROW(cadmate::bench::parse_parts_range("6"), std::invalid_argument);
    EXPECT_THROW(cadmate::bench::parse_parts_range("2-6x"), std::invalid_argument);
    cadmate::bench::BenchOptions o;
    EXPECT_EQ(cadmate::bench::validate(o), "");
    o.min_parts = 7;  // above max_parts (6)
    EXPECT_NE(cadmate::bench::validate(o), "");
}

// SPEC 5: no point moves more than `step` between consecutive checked poses, ends included.
// A translation of length L moves every point by L, so one action needs ceil(L / step)
// steps, ceil(L / step) + 1 poses; each later action adds its own steps (its start is the
// previous end). A rotation by a about one axis moves a point at radius r by at most r a.
TEST(BenchDensePoses, StraightMoveCountMatchesClosedForm) {
    using cadmate::bench::dense_poses;
    const double step = 0.05;
    // L = 0.37: 7.4 steps of 0.05 -> 8 steps, 9 poses.
    const auto one = dense_poses({1, 2, 3, 0, 0, 0}, {{0.37, 0, 0, 0, 0, 0}}, 1.0, step);
    ASSERT_EQ(one.size(), 9u);
    EXPECT_DOUBLE_EQ(one.front().pose[0], 1.0);
    EXPECT_DOUBLE_EQ(one.back().pose[0], 1.37);
    for (size_t k = 1; k < one.size(); ++k) EXPECT_LE(one[k].pose[0] - one[k - 1].pose[0], step + 1e-12);
    // Then 0.23 along y: 4.6 -> 5 more steps, 5 more poses (the shared start is not repeated).
    const auto two = dense_poses({0, 0, 0, 0, 0, 0}, {{0.37, 0, 0, 0, 0, 0}, {0, 0.23, 0, 0, 0, 0}}, 1.0, step);
    ASSERT_EQ(two.size(), 9u + 5u);
    EXPECT_EQ(two[9].action, 1u);
    EXPECT_DOUBLE_EQ(two.back().pose[1], 0.23);
    EXPECT_DOUBLE_EQ(two.back().pose[0], 0.37);
    // Rotation 0.13 rad about z at radius 2: 0.26 / 0.05 = 5.2 -> 6 steps, 7 poses.
    EXPECT_EQ(dense_poses({0, 0, 0, 0, 0, 0}, {{0, 0, 0, 0, 0, 0.13}}, 2.0, step).size(), 7u);
    // A zero action still checks both its ends (n >= 1).
    EXPECT_EQ(dense_poses({0, 0, 0, 0, 0, 0}, {{0, 0, 0, 0, 0, 0}}, 2.0, step).size(), 2u);
}

// The peg (1 x 1 x 3, centre z 6) comes down 4.3 onto the slab (6 x 6 x 1, top at z 0.5):
// it ends 0.3 deep. With eps = step = 0.03 the move has ceil(4.3 / 0.03) = 144 steps, 145
// poses. At pose k the peg's bottom is at 4.5 - 4.3 k / 144, so its penetration is
// p = 4.3 k / 144 - 4 (flat face into a thick slab: max(P, D) = p); the verdict must be 1
// from p >= eps + eps/4 on and 0 up to p <= eps - eps/4 (SPEC 5's accuracy contract).
TEST(BenchPoseDump, StraightMoveIntoSlab) {
    const fs::path dir = temp_dir("dump");
    cadmate::write_dataset((dir / "ds").string(), {cadmate::test_assemblies::peg_on_slab()});
    {
        std::ofstream r(dir / "r.jsonl");
        r << json{{"assembly", "peg-on-slab"},
                  {"mode", "plain"},
                  {"text", "<trajectory>Select <|Part_1|> to assemble, <|begin_of_action|>[0, 0, -4.3, 0, 0, 0]"
                           "<|end_of_action|></trajectory>"}}
                 .dump()
          << "\n";
    }
    const auto run = run_cli("bench --workload sweep --dataset " + (dir / "ds").string() + " --rollouts-file " +
                             (dir / "r.jsonl").string() + " --eps 0.03 --repeats 1 --warmup 0 --dump-poses " +
                             (dir / "p.jsonl").string());
    ASSERT_EQ(run.status, 0);
    std::ifstream f(dir / "p.jsonl");
    std::string line;
    ASSERT_TRUE(std::getline(f, line));
    const json j = json::parse(line);
    EXPECT_FALSE(std::getline(f, line)) << "one rollout, one move";
    EXPECT_EQ(j["moving"]["id"], "Part_1");
    ASSERT_EQ(j["placed"].size(), 1u);
    EXPECT_EQ(j["placed"][0]["id"], "Part_0");
    EXPECT_TRUE(fs::exists(j["placed"][0]["mesh"].get<std::string>()));
    const size_t n = size_t(std::ceil(4.3 / 0.03));
    ASSERT_EQ(n, 144u);
    ASSERT_EQ(j["poses"].size(), n + 1);
    ASSERT_EQ(j["verdict"].size(), n + 1);
    ASSERT_EQ(j["tight"].size(), n + 1);
    size_t checked = 0;
    for (size_t k = 0; k <= n; ++k) {
        EXPECT_NEAR(j["poses"][k][2].get<double>(), 6 - 4.3 * double(k) / double(n), 1e-12);
        const double p = 4.3 * double(k) / double(n) - 4;
        const int v = j["verdict"][k];
        if (p >= 0.03 * 1.25) {
            EXPECT_EQ(v, 1) << "pose " << k << " penetration " << p;
            EXPECT_EQ(j["hits"][k], json::array({0}));
            ++checked;
        } else if (p <= 0.03 * 0.75) {
            EXPECT_EQ(v, 0) << "pose " << k << " penetration " << p;
            ++checked;
        }
        if (p <= 0) EXPECT_EQ(j["tight"][k], 0) << "no overlap at all: clear at eps/8 too";
        if (p >= 0.03 / 8 * 1.25) EXPECT_EQ(j["tight"][k], 1) << "pose " << k;
    }
    EXPECT_GT(checked, n - 3);
    // The bench's own JSON names the dump and its totals.
    const json out = json::parse(run.out);
    EXPECT_EQ(out["dump"]["poses"], n + 1);
    EXPECT_EQ(out["dump"]["moves"], 1);
}

TEST(BenchCli, JsonShapeMedianAndUnits) {
    const fs::path dir = temp_dir("json");
    for (const std::string w : {"reward", "sweep", "chamfer", "eval"}) {
        SCOPED_TRACE(w);
        const auto run = run_cli("bench --workload " + w + " " + kSmall + " --inputs-out " + (dir / w).string());
        ASSERT_EQ(run.status, 0);
        const json j = json::parse(run.out);
        EXPECT_EQ(j["format"], "cadmate-bench/1");
        EXPECT_EQ(j["workload"], w);
        EXPECT_FALSE(j["machine"]["cpu"].get<std::string>().empty());
        EXPECT_GT(j["machine"]["cores"].get<unsigned>(), 0u);
        EXPECT_EQ(j["threads"], 2);
        EXPECT_EQ(j["device"]["ran"], "cpu");
        EXPECT_FALSE(j["commit"].get<std::string>().empty());
        EXPECT_EQ(j["inputs"]["rollouts"], 8);
        EXPECT_EQ(j["inputs"]["assemblies"], 1);  // one per 8 rollouts
        std::vector<double> runs = j["timing"]["runs_s"];
        ASSERT_EQ(runs.size(), 3u);
        std::sort(runs.begin(), runs.end());
        EXPECT_DOUBLE_EQ(j["timing"]["median_s"].get<double>(), runs[1]);
        EXPECT_DOUBLE_EQ(j["timing"]["min_s"].get<double>(), runs[0]);
        EXPECT_NEAR(j["timing"]["per_second"].get<double>(), j["timing"]["items"].get<double>() / runs[1], 1e-6);
        // What each workload counts, and a check of what it computed.
        if (w == "reward") {
            EXPECT_EQ(j["timing"]["unit"], "rollouts");
            EXPECT_EQ(j["timing"]["items"], 8);
            EXPECT_EQ(j["check"]["scored"], 8);
            // The last run's phases: parts of it, none negative, the sweep's geometry inside
            // the sweep (the CPU has no GPU parts).
            const json& sp = j["split"];
            const double total = runs.back();  // the largest run bounds the last one
            double sum = 0;
            for (const char* k : {"parse_execute_s", "sweep_s", "score_s"}) {
                ASSERT_TRUE(sp.contains(k)) << k;
                EXPECT_GE(sp[k].get<double>(), 0.0) << k;
                sum += sp[k].get<double>();
            }
            EXPECT_LE(sum, total + 1e-9);
            EXPECT_GT(sp["sweep_s"].get<double>(), 0.0);
            EXPECT_LE(sp["geometry_s"].get<double>(), sp["sweep_s"].get<double>());
            EXPECT_FALSE(sp.contains("gpu_sweep_s"));
        } else if (w == "sweep") {
            EXPECT_EQ(j["timing"]["unit"], "moves");
            EXPECT_EQ(j["check"]["moves_collided"].get<size_t>() + j["check"]["moves_clear"].get<size_t>(),
                      j["timing"]["items"].get<size_t>());
            // Skipping never checks more poses than the dense schedule has.
            EXPECT_LE(j["work"]["checked_poses"].get<size_t>(), j["work"]["dense_poses"].get<size_t>());
        } else if (w == "chamfer") {
            EXPECT_EQ(j["timing"]["unit"], "pairs");
            EXPECT_EQ(j["timing"]["items"], 1);  // one assembly: its first rollout against the GT
            // The same CD as `cadmate eval` reports for that rollout (--pick first) on the
            // written inputs: its own pipeline (execution, sampling, union) to the same number.
            const fs::path in = dir / w;
            ASSERT_EQ(run_cli("eval --dataset " + (in / "dataset").string() + " --rollouts " +
                              (in / "rollouts.jsonl").string() + " --points 64 --out " + (in / "eval.json").string())
                          .status,
                      0);
            std::ifstream f(in / "eval.json");
            const json e = json::parse(f);
            const double cd = j["check"]["assembly_cd"][0]["cd"];
            EXPECT_GT(cd, 0.0) << "the first synthetic rollout is a noisy one";
            EXPECT_DOUBLE_EQ(cd, e["assemblies"][0]["cd"].get<double>());
        } else {
            EXPECT_EQ(j["timing"]["unit"], "assemblies");
            EXPECT_EQ(j["check"]["rows"], 1);
        }
    }
}

TEST(BenchCli, GivenDatasetGetsRolloutsAroundItsGt) {
    const fs::path dir = temp_dir("given");
    cadmate::write_dataset((dir / "ds").string(), {cadmate::test_assemblies::peg_on_slab()});
    const auto run = run_cli("bench --workload reward --dataset " + (dir / "ds").string() +
                             " --rollouts 3 --eps 0.1 --repeats 1 --warmup 0");
    ASSERT_EQ(run.status, 0);
    const json j = json::parse(run.out);
    EXPECT_EQ(j["inputs"]["assemblies"], 1);
    EXPECT_EQ(j["inputs"]["rollouts"], 3);
    EXPECT_EQ(j["check"]["scored"], 3);
    EXPECT_EQ(j["config"]["dataset"], fs::absolute(dir / "ds").lexically_normal().string());
}

TEST(BenchCli, BadFlagValuesAreUsageErrors) {
    for (const std::string bad : {"--parts 5-3", "--parts 1-4", "--parts abc", "--parts 2-16", "--repeats 0",
                                  "--warmup -1", "--workload nope", "--device gpu", "--eps -1", "--eps 0",
                                  "--rollouts 0", "--threads -2", "--workload reward --dump-poses x.jsonl",
                                  "--rollouts-file r.jsonl", "--rollouts abc"}) {
        SCOPED_TRACE(bad);
        EXPECT_EQ(run_cli("bench " + bad).status, 2);
    }
}

TEST(BenchCli, CudaWithoutKernelsIsARuntimeFailure) {
    // --device cuda goes through select_device: on a build or machine without a GPU it fails
    // with the reason (exit 1), never silently running on the CPU.
    const auto run = run_cli("bench --device cuda " + kSmall);
    if (run.status == 0) {
        EXPECT_EQ(json::parse(run.out)["device"]["ran"], "cuda");
    } else {
        EXPECT_EQ(run.status, 1);
    }
}
