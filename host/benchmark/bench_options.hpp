// What `cadmate bench` measures (issue 6): the workload, its scale and the run protocol.
// Validation is separate from the CLI so a bad value is a usage error with one message.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <utility>

namespace cadmate::bench {

struct BenchOptions {
    std::string workload = "reward";  // reward | sweep | chamfer | eval
    size_t rollouts = 64;
    size_t assemblies = 0;            // 0: one per 8 rollouts (rollouts_around_gt's block)
    int min_parts = 2, max_parts = 6; // base included
    size_t part_triangles = 0;        // 0: the synth default tessellation
    double eps = 0.01;
    double step = 0;                  // 0: eps
    int threads = 0;                  // 0: all cores
    std::string device = "cpu";       // cpu | cuda | auto
    int repeats = 5, warmup = 1;
    uint64_t seed = 1;
    size_t points = 2048;             // chamfer, eval: samples per part
    std::string dataset, rollouts_file;  // given: benchmark these instead of synthetic inputs
    std::string inputs_out;           // write the synthetic inputs here (then read them back)
    std::string dump_poses;           // sweep: write every dense checked pose and our verdicts
    bool move_reuse = true;           // reward, sweep: identical moves of a batch swept once

    double sweep_step() const { return step > 0 ? step : eps; }
};

// "MIN-MAX" -> (MIN, MAX); throws std::invalid_argument naming the flag.
std::pair<int, int> parse_parts_range(const std::string& text);

// Empty when the options are usable, else the reason (a usage error).
std::string validate(const BenchOptions& o);

}  // namespace cadmate::bench
