// What a part's geometry build produces, part by part, for A/B runs of build changes (a
// measurement, not a unit test): the parts of bench_sweep's workload (10-part synthetic
// assemblies of seed 4242, ~2k triangles a part), then the real assemblies under an optional
// dataset folder, each built on one thread. One line per part: its size, the topology flags, whether
// the pseudo-normal shortcut survived the checks (sweep/shortcut_checks.hpp), the BVH's node count, and every deep
// point with its depth as bits; then the total build time on stderr. Two builds that print
// the same lines give every query the same answers; their times are the speed-up.
//   geometry_fingerprint [ASSEMBLIES=2] [TRIANGLES=2000] [DATASET_DIR]
#include <oneapi/tbb/task_arena.h>

#include <chrono>
#include <cinttypes>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "data/dataset_io.hpp"
#include "sweep/part_geometry.hpp"
#include "sweep_workload.hpp"

using namespace cadmate;

namespace {

uint64_t bits(double x) {
    uint64_t b = 0;
    std::memcpy(&b, &x, sizeof b);
    return b;
}

double print_parts(const std::vector<Assembly>& assemblies) {
    double seconds = 0;
    for (const Assembly& a : assemblies)
        for (const Part& part : a.parts) {
            std::shared_ptr<const PartGeometry> g;
            const auto t0 = std::chrono::steady_clock::now();
            tbb::task_arena(1).execute([&] { g = build_part_geometry(*part.mesh); });
            seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
            std::printf("%s %s verts %zu tris %zu integer_winding %d closed %d nodes %zu deep", a.id.c_str(), part.id.c_str(),
                        g->v.size(), g->tri.size(), int(g->integer_winding), int(g->closed), g->bvh.nodes.size());
            for (const DeepPoint& d : g->deep)
                std::printf(" (%016" PRIx64 " %016" PRIx64 " %016" PRIx64 " %016" PRIx64 ")", bits(d.p.x()),
                            bits(d.p.y()), bits(d.p.z()), bits(d.depth));
            std::printf("\n");
        }
    return seconds;
}

}  // namespace

int main(int argc, char** argv) {
    const int count = argc > 1 ? std::atoi(argv[1]) : 2;
    const int triangles = argc > 2 ? std::atoi(argv[2]) : 2000;
    if (count < 0 || triangles < 12) {
        std::fprintf(stderr, "usage: geometry_fingerprint [ASSEMBLIES>=0] [TRIANGLES>=12] [DATASET_DIR]\n");
        return 2;
    }
    const std::vector<Assembly> synthetic = count > 0 ? sweep_bench::assemblies(count, triangles) : std::vector<Assembly>{};
    const double synthetic_s = print_parts(synthetic);
    size_t synthetic_parts = 0;
    for (const Assembly& a : synthetic) synthetic_parts += a.parts.size();
    std::fprintf(stderr, "geometry_fingerprint: %zu synthetic parts built in %.3f s (one thread)\n", synthetic_parts,
                 synthetic_s);
    if (argc > 3) {
        const Dataset loaded = load_dataset(argv[3]);
        for (const auto& [id, why] : loaded.failed) std::fprintf(stderr, "skipped %s: %s\n", id.c_str(), why.c_str());
        size_t parts = 0;
        for (const Assembly& a : loaded.assemblies) parts += a.parts.size();
        const double real_s = print_parts(loaded.assemblies);
        std::fprintf(stderr, "geometry_fingerprint: %zu parts of %s built in %.3f s (one thread)\n", parts, argv[3],
                     real_s);
    }
    return 0;
}
