// Headless render time (issue 7): one 512 x 512 view of a 10-part synthetic assembly
// (assembled, standard view 45), by supersampling factor, plus the pieces around it.
//   BM_RenderView/ss:      GL draw (OSMesa llvmpipe) + read-back + box filter, per view
//   BM_RenderViewPng/ss:   the same plus the PNG file write
//   BM_PrepareMeshes:      weld, feature edges, crease normals for all 10 parts (once per assembly)
//   BM_ReferenceView:      A.1 scoring of the 40 candidate views (Embree rays, 256 samples a part)
// Run: ./build/bench_render [--benchmark_filter=...]. llvmpipe uses every core (LP_NUM_THREADS
// caps it); timings are wall time (UseRealTime), since the rasteriser threads are not ours.
#include <benchmark/benchmark.h>

#include <filesystem>

#include "render/assembly_scene.hpp"
#include "render/png_io.hpp"
#include "render/reference_view.hpp"
#include "render/scene_renderer.hpp"
#include "synth/synth.hpp"

using namespace cadmate;

namespace {

const Assembly& assembly() {
    static const Assembly a = [] {
        SynthOptions so;
        so.seed = 1;
        so.min_parts = so.max_parts = 10;
        so.segments = 32;
        return synth_assembly(so, 0);
    }();
    return a;
}

size_t triangles() {
    size_t n = 0;
    for (const Part& p : assembly().parts) n += p.mesh->triangles.size();
    return n;
}

void BM_RenderView(benchmark::State& state) {
    const AssemblyScene scene(assembly());
    RenderOptions ro;
    ro.size = 512;
    ro.supersample = int(state.range(0));
    SceneRenderer r(ro);
    const auto objects = scene.objects(scene.final_poses());
    const Camera cam = standard_camera(0);
    for (auto _ : state) benchmark::DoNotOptimize(r.render(objects, cam));
    state.counters["triangles"] = double(triangles());
    state.counters["views/s"] = benchmark::Counter(double(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_RenderView)->Arg(1)->Arg(2)->Arg(3)->Arg(4)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_RenderViewPng(benchmark::State& state) {
    const AssemblyScene scene(assembly());
    RenderOptions ro;
    ro.size = 512;
    ro.supersample = int(state.range(0));
    SceneRenderer r(ro);
    const auto objects = scene.objects(scene.final_poses());
    const std::string path = (std::filesystem::temp_directory_path() / "cadmate-bench-render.png").string();
    for (auto _ : state) write_png(path, r.render(objects, standard_camera(0)));
    state.counters["bytes"] = double(std::filesystem::file_size(path));
    std::filesystem::remove(path);
}
BENCHMARK(BM_RenderViewPng)->Arg(3)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_PrepareMeshes(benchmark::State& state) {
    for (auto _ : state) {
        AssemblyScene scene(assembly());
        benchmark::DoNotOptimize(&scene);
    }
}
BENCHMARK(BM_PrepareMeshes)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_ReferenceView(benchmark::State& state) {
    std::vector<Pose> poses;
    for (const Part& p : assembly().parts) poses.push_back(p.final_pose);
    for (auto _ : state) benchmark::DoNotOptimize(choose_reference_view(assembly(), poses));
}
BENCHMARK(BM_ReferenceView)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
