#include "benchmark/pose_dump.hpp"

#include <oneapi/tbb/parallel_for.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "benchmark/dense_poses.hpp"
#include "execute/execute.hpp"
#include "sweep/hd/hd_pair_test.hpp"
#include "sweep/hd/hd_pose.hpp"
#include "sweep/sweep.hpp"

namespace cadmate::bench {
namespace fs = std::filesystem;

namespace {

std::string mesh_file(const Assembly& a, const Part& p) {
    return fs::absolute(fs::path(a.dir) / p.mesh_path).lexically_normal().string();
}

nlohmann::json pose_json(const Pose& p) { return nlohmann::json(std::vector<double>(p.begin(), p.end())); }

// One move's line: dense poses, and at each the pair test against every placed part.
nlohmann::json move_line(const Assembly& a, const AssemblyGeometry& g, const ExecutedMove& mv, size_t rollout,
                         size_t line, double eps, double step, uint64_t& colliding, uint64_t& count) {
    nlohmann::json j;
    j["rollout"] = rollout;
    j["line"] = line;
    j["assembly"] = a.id;
    j["assembly_dir"] = fs::absolute(a.dir).lexically_normal().string();
    j["turn"] = mv.turn;
    const Part& moving = a.parts[size_t(mv.part)];
    j["moving"] = {{"id", moving.id}, {"mesh", mesh_file(a, moving)}};
    std::vector<size_t> placed;  // the placed set of sweep_move (collide with placed)
    nlohmann::json pj = nlohmann::json::array();
    for (size_t k = 0; k < a.parts.size(); ++k) {
        if (int(k) == mv.part || !g[k] || !mv.placed[k]) continue;
        placed.push_back(k);
        pj.push_back({{"id", a.parts[k].id}, {"mesh", mesh_file(a, a.parts[k])}, {"pose", pose_json(mv.world[k])}});
    }
    j["placed"] = std::move(pj);
    j["eps"] = eps;
    j["step"] = step;

    const std::vector<DensePose> poses = dense_poses(mv.start, mv.actions, g[size_t(mv.part)]->radius, step);
    const hd::GeomView mview = view(*g[size_t(mv.part)]);
    std::vector<hd::GeomView> oview;
    std::vector<hd::Rigid> oT;
    for (size_t k : placed) {
        oview.push_back(view(*g[k]));
        oT.push_back(hd::pose_rigid(mv.world[k].data()));
    }
    nlohmann::json P = nlohmann::json::array(), A = nlohmann::json::array(), S = nlohmann::json::array(),
                   V = nlohmann::json::array(), H = nlohmann::json::array(), D = nlohmann::json::array(),
                   TV = nlohmann::json::array();
    PairTolerance tol = sweep_tolerance(eps, 0);  // step: each pose's, below
    // A second verdict at eps / 8 for the poses clear at eps: it tells touching (clear at
    // both) from a shallow cut within the tolerance (colliding at eps / 8), which is how
    // docs/baselines.md explains a tool that counts every contact.
    PairTolerance tight = sweep_tolerance(eps / kTightDivisor, 0);
    for (const DensePose& dp : poses) {
        tol.step = dp.step;
        const hd::Rigid T = hd::pose_rigid(dp.pose.data());
        nlohmann::json hits = nlohmann::json::array();
        double depth = 0;
        for (size_t o = 0; o < placed.size(); ++o) {
            const PairResult r = hd::test_pair(mview, T, oview[o], oT[o], tol);
            if (r.collide) {
                hits.push_back(o);
                depth = std::max(depth, r.depth);
            }
        }
        bool tight_hit = !hits.empty();
        for (size_t o = 0; o < placed.size() && !tight_hit; ++o)
            tight_hit = hd::test_pair(mview, T, oview[o], oT[o], tight).collide;
        TV.push_back(tight_hit ? 1 : 0);
        colliding += !hits.empty();
        ++count;
        P.push_back(pose_json(dp.pose));
        A.push_back(dp.action);
        S.push_back(dp.s);
        V.push_back(hits.empty() ? 0 : 1);
        H.push_back(std::move(hits));
        D.push_back(depth);
    }
    j["poses"] = std::move(P);
    j["action"] = std::move(A);
    j["s"] = std::move(S);
    j["verdict"] = std::move(V);
    j["hits"] = std::move(H);
    j["depth"] = std::move(D);
    j["tight_eps"] = tight.eps;
    j["tight"] = std::move(TV);
    return j;
}

}  // namespace

DumpTotals dump_poses(const std::string& path, const BenchInputs& in, double eps, double step) {
    if (in.dataset_path.empty())
        throw std::runtime_error("--dump-poses needs the dataset on disk: give --dataset or --inputs-out");
    GeometryCache cache;
    // One slot per record: lines in record order whatever the thread count.
    std::vector<std::vector<std::string>> lines(in.records.size());
    std::vector<uint64_t> colliding(in.records.size(), 0), count(in.records.size(), 0);
    tbb::parallel_for(size_t(0), in.records.size(), [&](size_t i) {
        const RolloutRecord& rec = in.records[i];
        if (!rec.error.empty()) return;
        const Assembly* a = in.dataset.find(rec.assembly);
        if (!a) return;
        const Execution ex = execute_rollout(*a, parse_record(rec));
        const auto g = cache.get(*a);
        for (const ExecutedMove& mv : ex.moves) {
            if (!(*g)[size_t(mv.part)]) continue;
            lines[i].push_back(move_line(*a, *g, mv, i, rec.line, eps, step, colliding[i], count[i]).dump());
        }
    });
    std::ofstream f(path, std::ios::binary);
    if (!f) throw std::runtime_error(path + ": cannot open for writing");
    DumpTotals t;
    for (size_t i = 0; i < lines.size(); ++i) {
        for (const std::string& l : lines[i]) {
            f << l << "\n";
            ++t.moves;
        }
        t.poses += count[i];
        t.colliding_poses += colliding[i];
    }
    if (!f) throw std::runtime_error(path + ": write failed");
    return t;
}

}  // namespace cadmate::bench
