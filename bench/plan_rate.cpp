// Issue 10 measurements (not a unit test: minutes): strip the trajectories of assemblies,
// plan them with the assembly-by-disassembly planner, and report per assembly and in total.
//   plan_rate dataset DIR [ID_FILTER [FIRST [COUNT]]]
//   plan_rate synth SEED COUNT [FIRST]     (CADMATE_CHECK_PARTS=MIN-MAX, CADMATE_CHECK_SEGMENTS=K)
// Each assembly is planned at eps 0.01; one that fails because its parts overlap at rest is
// planned again with the raised eps (--raise-eps), and both verdicts are printed. For
// assemblies that shipped a trajectory with one moving part (AutoMate) the angle between the
// planned removal and the shipped one (the reverse of the shipped insertion) is printed.
// Output: one JSON line per assembly on stdout, then a summary (by part count) on stderr.
// Threads: CADMATE_PLAN_THREADS (default: all cores).
#include <tbb/blocked_range.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <time.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <memory>
#include <mutex>
#include <string>

#include "check_inputs.hpp"
#include "data/dataset_io.hpp"
#include "plan/plan_dataset.hpp"
#include "plan/stripped.hpp"
#include "synth/synth.hpp"

using namespace cadmate;
using namespace cadmate::plan;

namespace {

// The shipped removal direction of a 2-part assembly: minus its last (insertion) action.
bool shipped_direction(const Assembly& a, Vec3& d) {
    if (!a.has_order || a.order.size() != 1) return false;
    const Part& p = a.parts[size_t(a.part_index(a.order[0]))];
    if (p.trajectory.empty()) return false;
    const Action& ins = p.trajectory.back();
    d = -Vec3(ins[0], ins[1], ins[2]);
    return d.norm() > 0;
}

struct Bucket {
    size_t n = 0, planned = 0, planned_raised = 0;
    double seconds = 0, cpu = 0;
};

// CPU time of the calling thread: the machine is shared, so wall time per assembly says more
// about the neighbours than about the planner.
double thread_cpu() {
    timespec t{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
    return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

}  // namespace

int main(int argc, char** argv) {
    if (argc < 3) {
        std::fprintf(stderr, "usage: %s dataset DIR [FILTER [FIRST [COUNT]]] | synth SEED COUNT [FIRST]\n", argv[0]);
        return 2;
    }
    std::vector<Assembly> input;
    const std::string mode = argv[1];
    if (mode == "synth" && argc >= 4) {
        SynthOptions so = check::synth_options_from_env(std::strtoull(argv[2], nullptr, 10), std::atoi(argv[3]));
        const int first = argc >= 5 ? std::atoi(argv[4]) : 0;
        for (int i = first; i < so.count; ++i) input.push_back(synth_assembly(so, i));
    } else {
        Dataset d = load_dataset(argv[2]);
        const std::string filter = argc >= 4 ? argv[3] : "";
        const size_t first = argc >= 5 ? std::strtoul(argv[4], nullptr, 10) : 0;
        const size_t count = argc >= 6 ? std::strtoul(argv[5], nullptr, 10) : SIZE_MAX;
        size_t k = 0;
        for (auto& a : d.assemblies) {
            if (a.id.find(filter) == std::string::npos) continue;
            if (k++ < first || input.size() >= count) continue;
            input.push_back(std::move(a));
        }
    }
    std::unique_ptr<tbb::global_control> limit;
    if (const char* t = std::getenv("CADMATE_PLAN_THREADS"))
        limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, size_t(std::atoi(t)));

    std::mutex io;
    std::map<size_t, Bucket> by_parts;
    size_t within5 = 0, with_dir = 0;
    const auto t0 = std::chrono::steady_clock::now();
    tbb::parallel_for(tbb::blocked_range<size_t>(0, input.size(), 1), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t i = r.begin(); i != r.end(); ++i) {
            const Assembly& a = input[i];
            const Assembly s = stripped(a);
            PlanOptions o;
            const double c0 = thread_cpu();
            AssemblyPlan p = plan_one(s, o, 0);
            std::string first_reason;
            bool raised = false;
            double seconds = p.seconds;
            if (p.status != PlanStatus::Planned && !p.disassembly.rest.pairs.empty()) {
                first_reason = p.reason;
                o.raise_eps = true;
                p = plan_one(s, o, 0);
                seconds += p.seconds;
                raised = true;
            }
            const double cpu = thread_cpu() - c0;
            auto j = plan_json(p, s);
            j["seconds"] = seconds;
            j["cpu_seconds"] = cpu;
            j["overlap_flag"] = a.overlap_flag;
            if (raised) j["at_eps_0.01"] = first_reason;
            Vec3 want;
            double angle = -1;
            if (p.status == PlanStatus::Planned && shipped_direction(a, want)) {
                const Vec3 got = p.disassembly.removals.back().direction();
                angle = std::acos(std::clamp(got.dot(want.normalized()), -1.0, 1.0)) * 180 / M_PI;
                j["angle_to_shipped_deg"] = angle;
            }
            std::lock_guard<std::mutex> lock(io);
            std::printf("%s\n", j.dump().c_str());
            std::fflush(stdout);
            Bucket& b = by_parts[a.parts.size()];
            ++b.n;
            b.planned += p.status == PlanStatus::Planned && !raised;
            b.planned_raised += p.status == PlanStatus::Planned && raised;
            b.seconds += seconds;
            b.cpu += cpu;
            if (angle >= 0) {
                ++with_dir;
                within5 += angle <= 5.0;
            }
        }
    });
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    Bucket all;
    std::fprintf(stderr,
                 "parts | assemblies | planned at eps 0.01 | planned with raised eps | mean wall s | mean CPU s | "
                 "assemblies per CPU-minute\n");
    for (const auto& [n, b] : by_parts) {
        std::fprintf(stderr, "%zu | %zu | %zu | %zu | %.2f | %.2f | %.2f\n", n, b.n, b.planned, b.planned_raised,
                     b.seconds / double(b.n), b.cpu / double(b.n), 60.0 * double(b.n) / b.cpu);
        all.n += b.n, all.planned += b.planned, all.planned_raised += b.planned_raised, all.seconds += b.seconds;
        all.cpu += b.cpu;
    }
    std::fprintf(stderr, "all | %zu | %zu | %zu | %.2f | %.2f | %.2f\n", all.n, all.planned, all.planned_raised,
                 all.n ? all.seconds / double(all.n) : 0.0, all.n ? all.cpu / double(all.n) : 0.0,
                 all.cpu > 0 ? 60.0 * double(all.n) / all.cpu : 0.0);
    std::fprintf(stderr, "wall %.1f s (%.2f assemblies/min on this machine); shipped direction recovered within 5 deg: %zu of %zu\n",
                 wall, wall > 0 ? 60.0 * double(all.n) / wall : 0.0, within5, with_dir);
    return 0;
}
