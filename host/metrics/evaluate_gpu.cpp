// The evaluation with its Chamfer distances on the GPU; see evaluate_gpu.hpp. The host does
// what is cheap and sequential in nature (sampling on a cache miss, the normalisation, the
// pick, PA, the buckets); every CD is one pair of a batch of the fused kernel.
#include "metrics/evaluate_gpu.hpp"

#include "device/device_select.hpp"

#if CADMATE_HAVE_CUDA
#include <oneapi/tbb/global_control.h>
#include <oneapi/tbb/parallel_for.h>

#include <chrono>
#include <limits>
#include <memory>
#include <stdexcept>

#include "kernels/chamfer/chamfer_gpu.hpp"
#include "kernels/common/device_buffer.hpp"
#include "metrics/chamfer_twin.hpp"
#include "metrics/surface_sampling.hpp"
#endif

namespace cadmate {

#if !CADMATE_HAVE_CUDA

struct DeviceSamples {};

EvalReport evaluate_gpu(const Dataset&, const EvalInputs&, const EvalOptions&, SampleCache&, GpuEvalStats*) {
    throw DeviceUnavailable("eval on cuda: this build has no CUDA kernels (docs/gpu.md)");
}

#else

struct DeviceSamples {
    gpu::DeviceBuffer points;  // parts x per_part x 3 doubles, part after part
    uint32_t parts = 0, per_part = 0;
};

namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// MMD pairs per kernel batch: bounds the host and device descriptor arrays.
constexpr size_t kMmdPairsPerBatch = size_t(1) << 22;

struct Work {
    bool active = false;
    std::string skip;
    std::string key;
    Normalisation norm;
    std::shared_ptr<const DeviceSamples> dev;
    std::vector<double> host;  // the samples to upload on a cache miss
    size_t parts = 0;
    size_t considered = 0;     // candidates scored: 1 (first) or all (best)
    // Filled while building the batch: cloud and pair indices.
    uint32_t gt_union = 0;
    std::vector<uint32_t> pred_union;  // per candidate considered
    size_t union_pair0 = 0, part_pair0 = 0;  // first pair of each kind
    size_t picked = 0;
};

std::string cache_key(const Assembly& a, const EvalOptions& opt) {
    return a.id + "|points=" + std::to_string(opt.points) + "|seed=" + std::to_string(opt.seed);
}

// Normalisation and (on a miss) the samples; the same checks and messages as the CPU path.
void prepare(const Assembly& a, const std::vector<EvalCandidate>& cands, const EvalOptions& opt,
             SampleCache& cache, Work& w) {
    w.key = cache_key(a, opt);
    w.parts = a.parts.size();
    w.dev = cache.find(w.key);
    if (w.dev) {
        w.norm = gt_normalisation(a);
    } else {
        const AssemblySamples s = sample_assembly(a, opt.points, opt.seed);
        w.norm = s.norm;
        w.host.reserve(w.parts * opt.points * 3);
        for (const auto& part : s.local)
            for (const Vec3& p : part) w.host.insert(w.host.end(), {p.x(), p.y(), p.z()});
    }
    w.considered = opt.pick == Pick::First ? 1 : cands.size();
    for (size_t k = 0; k < w.considered; ++k)
        if (cands[k].poses.size() != w.parts) throw std::invalid_argument("place_parts: one pose per part expected");
    w.active = true;
}

std::shared_ptr<const DeviceSamples> upload(const Work& w, size_t per_part) {
    auto d = std::make_shared<DeviceSamples>();
    d->points = gpu::DeviceBuffer::from(w.host);
    d->parts = uint32_t(w.parts);
    d->per_part = uint32_t(per_part);
    return d;
}

}  // namespace

EvalReport evaluate_gpu(const Dataset& ds, const EvalInputs& in, const EvalOptions& opt, SampleCache& cache,
                        GpuEvalStats* stats_out) {
    if (opt.points == 0) throw std::invalid_argument("eval: --points must be at least 1");
    if (in.per_assembly.size() != ds.assemblies.size())
        throw std::invalid_argument("eval: inputs do not match the dataset");
    if (opt.points > std::numeric_limits<uint32_t>::max() / 64)
        throw std::invalid_argument("eval on cuda: --points too large for the kernel's 32-bit indices");
    std::unique_ptr<tbb::global_control> limit;
    if (opt.threads > 0)
        limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, size_t(opt.threads));
    GpuEvalStats st;
    const size_t n = opt.points;

    // 1. Host side, in parallel: normalisation, samples on a miss.
    std::vector<Work> work(ds.assemblies.size());
    tbb::parallel_for(size_t(0), ds.assemblies.size(), [&](size_t i) {
        if (in.per_assembly[i].empty()) return;
        try {
            prepare(ds.assemblies[i], in.per_assembly[i], opt, cache, work[i]);
        } catch (const std::exception& e) {
            work[i] = Work{};
            work[i].skip = e.what();
        }
    });

    // 2. Uploads (once per assembly while cached).
    auto t = Clock::now();
    for (Work& w : work) {
        if (!w.active) continue;
        if (w.dev) {
            ++st.cache_hits;
            continue;
        }
        w.dev = cache.insert(w.key, upload(w, n), w.host.size() * sizeof(double));
        st.bytes_uploaded += w.host.size() * sizeof(double);
        ++st.assemblies_uploaded;
        std::vector<double>().swap(w.host);
    }
    st.upload_s = since(t);

    // 3. One batch: every considered candidate's union vs the GT union, and its parts vs
    // the GT parts (X = prediction, Y = GT, as the CPU path calls them).
    std::vector<gpu::ChamferCloud> clouds;
    std::vector<gpu::PlaceTransform> tfs;
    std::vector<gpu::ChamferPair> pairs;
    auto add_clouds = [&](const Work& w, const std::vector<Pose>& poses) {
        const uint32_t tf0 = uint32_t(tfs.size());
        for (const Pose& p : poses) tfs.push_back(place_transform(p, w.norm.centre, w.norm.side));
        const double* base = w.dev->points.as<const double>();
        const uint32_t u = uint32_t(clouds.size());
        clouds.push_back({base, uint32_t(w.parts * n), uint32_t(n), tf0, 0});
        for (size_t p = 0; p < w.parts; ++p) clouds.push_back({base + 3 * p * n, uint32_t(n), uint32_t(n), uint32_t(tf0 + p), 0});
        return u;  // the union; part p is u + 1 + p
    };
    for (size_t i = 0; i < work.size(); ++i) {
        Work& w = work[i];
        if (!w.active) continue;
        const Assembly& a = ds.assemblies[i];
        std::vector<Pose> gt;
        for (const Part& p : a.parts) gt.push_back(p.final_pose);
        w.gt_union = add_clouds(w, gt);
        for (size_t k = 0; k < w.considered; ++k) w.pred_union.push_back(add_clouds(w, in.per_assembly[i][k].poses));
        w.union_pair0 = pairs.size();
        for (uint32_t u : w.pred_union) pairs.push_back({u, w.gt_union});
        w.part_pair0 = pairs.size();
        for (uint32_t u : w.pred_union)
            for (size_t p = 0; p < w.parts; ++p) pairs.push_back({uint32_t(u + 1 + p), uint32_t(w.gt_union + 1 + p)});
    }
    t = Clock::now();
    gpu::ChamferGpu kernel;
    std::vector<double> cd;
    if (!pairs.empty()) {
        kernel.set(clouds, tfs, pairs);
        kernel.launch();
        cd = kernel.results();
    }
    st.chamfer_s = since(t);
    st.pairs += pairs.size();

    // 4. Rows: the pick (lowest assembly CD, the earlier candidate on ties), PA.
    EvalReport rep;
    rep.bad_lines = in.bad_lines;
    std::vector<uint32_t> gt_clouds, gen_clouds;
    for (size_t i = 0; i < work.size(); ++i) {
        Work& w = work[i];
        if (!w.active) {
            rep.skipped.push_back({ds.assemblies[i].id, in.per_assembly[i].empty() ? "no candidate line" : w.skip});
            continue;
        }
        for (size_t k = 1; k < w.considered; ++k)
            if (cd[w.union_pair0 + k] < cd[w.union_pair0 + w.picked]) w.picked = k;
        const Assembly& a = ds.assemblies[i];
        const EvalCandidate& c = in.per_assembly[i][w.picked];
        EvalRow row;
        row.id = a.id;
        row.assembly = i;
        row.parts = a.parts.size();
        row.cd = cd[w.union_pair0 + w.picked];
        row.line = c.line;
        row.candidates = in.per_assembly[i].size();
        row.notes = c.notes;
        row.side = w.norm.side;
        row.poses = c.poses;
        std::vector<double> part_cd(w.parts);
        for (size_t p = 0; p < w.parts; ++p) {
            part_cd[p] = cd[w.part_pair0 + w.picked * w.parts + p];
            row.part_cd.emplace_back(a.parts[p].id, part_cd[p]);
        }
        row.pa = part_accuracy(part_cd, opt.tau);
        rep.rows.push_back(std::move(row));
        gt_clouds.push_back(w.gt_union);
        gen_clouds.push_back(w.pred_union[w.picked]);
    }
    for (const auto& [id, err] : ds.failed) rep.skipped.push_back({id, "failed to load: " + err});

    // 5. MMD: CD(GT g, picked s) for all g, s (X = GT as the CPU path has it); the minimum
    // per g, the lowest s on ties. Batches of whole GT rows.
    t = Clock::now();
    const size_t R = rep.rows.size();
    if (R > 0) {
        const size_t rows_per_batch = std::max<size_t>(1, kMmdPairsPerBatch / R);
        for (size_t g0 = 0; g0 < R; g0 += rows_per_batch) {
            const size_t g1 = std::min(R, g0 + rows_per_batch);
            std::vector<gpu::ChamferPair> mp;
            mp.reserve((g1 - g0) * R);
            for (size_t g = g0; g < g1; ++g)
                for (size_t s = 0; s < R; ++s) mp.push_back({gt_clouds[g], gen_clouds[s]});
            kernel.set(clouds, tfs, mp);
            kernel.launch();
            const std::vector<double> m = kernel.results();
            st.pairs += mp.size();
            for (size_t g = g0; g < g1; ++g) {
                size_t best = 0;
                for (size_t s = 1; s < R; ++s)
                    if (m[(g - g0) * R + s] < m[(g - g0) * R + best]) best = s;
                rep.rows[g].mmd_cd = m[(g - g0) * R + best];
                rep.rows[g].mmd_match = best;
            }
        }
    }
    st.mmd_s = since(t);

    std::vector<RowMetrics> rm;
    for (const auto& r : rep.rows) rm.push_back({r.parts, r.cd, r.pa, r.mmd_cd});
    rep.summary = summarise_buckets(rm);
    rep.mmd = rep.summary.front().second.mmd;
    if (stats_out) *stats_out = st;
    return rep;
}

#endif

}  // namespace cadmate
