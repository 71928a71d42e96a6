// Per-assembly metrics, MMD and buckets; see eval_metrics.hpp for the definitions.
#include "metrics/eval_metrics.hpp"

#include <oneapi/tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "metrics/surface_sampling.hpp"

namespace cadmate {

Normalisation gt_normalisation(const Assembly& a) {
    Aabb box;
    for (const Part& p : a.parts) {
        if (!p.mesh) throw std::invalid_argument(a.id + ": " + p.id + " has no mesh loaded");
        const RigidTransform tf = pose_transform(p.final_pose);
        for (const auto& v : p.mesh->vertices) box.extend(tf.apply(v.cast<double>()));
    }
    Normalisation n;
    if (box.empty()) throw std::invalid_argument(a.id + ": no vertices to take the GT bounding box of");
    n.centre = box.centre();
    n.side = box.size().maxCoeff();
    if (!std::isfinite(n.side) || !(n.side > 0.0) || !n.centre.allFinite())
        throw std::invalid_argument(a.id + ": degenerate GT bounding box (largest side " + std::to_string(n.side) + ")");
    return n;
}

AssemblySamples sample_assembly(const Assembly& a, size_t n, uint64_t seed) {
    AssemblySamples s;
    s.norm = gt_normalisation(a);
    s.local.reserve(a.parts.size());
    for (const Part& p : a.parts) {
        try {
            s.local.push_back(sample_surface(*p.mesh, n, sample_key(a.id, p.id, seed)));
        } catch (const std::invalid_argument& e) {
            throw std::invalid_argument(a.id + ": " + p.id + " (" + p.mesh_path + "): " + e.what());
        }
    }
    return s;
}

std::vector<Cloud> place_parts(const AssemblySamples& s, const std::vector<Pose>& poses) {
    if (poses.size() != s.local.size()) throw std::invalid_argument("place_parts: one pose per part expected");
    std::vector<Cloud> out(s.local.size());
    for (size_t i = 0; i < s.local.size(); ++i) place_points(s.local[i], poses[i], s.norm.centre, s.norm.side, out[i]);
    return out;
}

std::vector<Cloud> place_parts_gt(const AssemblySamples& s, const Assembly& a) {
    std::vector<Pose> poses;
    for (const Part& p : a.parts) poses.push_back(p.final_pose);
    return place_parts(s, poses);
}

Cloud union_of_parts(const std::vector<Cloud>& parts) {
    Cloud out;
    size_t n = 0;
    for (const Cloud& c : parts) n += c.size();
    out.reserve(n);
    for (const Cloud& c : parts) out.insert(out.end(), c.begin(), c.end());
    return out;
}

double part_accuracy(const std::vector<double>& part_cd, double tau) {
    if (part_cd.empty()) return 0.0;
    size_t ok = 0;
    for (double cd : part_cd) ok += cd <= tau ? 1 : 0;
    return double(ok) / double(part_cd.size());
}

std::vector<double> part_chamfer(const std::vector<CloudIndex>& gt, const std::vector<CloudIndex>& pred) {
    if (gt.size() != pred.size()) throw std::invalid_argument("part_chamfer: part counts differ");
    std::vector<double> out(gt.size());
    for (size_t i = 0; i < gt.size(); ++i) out[i] = chamfer_distance(pred[i], gt[i]);
    return out;
}

std::vector<MmdMatch> mmd_matches(const std::vector<CloudIndex>& gt, const std::vector<CloudIndex>& gen,
                                  const MmdOptions& opt) {
    if (gen.empty()) throw std::invalid_argument("MMD: the generated set is empty");
    if (opt.paired && gen.size() != gt.size()) throw std::invalid_argument("MMD: paired sets differ in size");
    std::vector<MmdMatch> out(gt.size());
    tbb::parallel_for(size_t(0), gt.size(), [&](size_t g) {
        MmdMatch best{std::numeric_limits<double>::infinity(), gen.size(), 0};
        size_t tried = 0;
        auto consider = [&](size_t s) {
            ++tried;
            const double cd = chamfer_distance_bounded(gt[g], gen[s], opt.prune ? best.cd : kNoBound);
            // Equal CDs go to the lower index whatever order they were tried in.
            if (cd < best.cd || (cd == best.cd && s < best.index)) best.cd = cd, best.index = s;
        };
        const size_t first = opt.paired ? g : gen.size();
        if (first < gen.size()) consider(first);
        if (!opt.prune) {
            for (size_t s = 0; s < gen.size(); ++s)
                if (s != first) consider(s);
        } else {
            std::vector<std::pair<double, size_t>> order;
            order.reserve(gen.size());
            for (size_t s = 0; s < gen.size(); ++s)
                if (s != first) order.emplace_back(chamfer_lower_bound(gt[g], gen[s]), s);
            std::sort(order.begin(), order.end());
            for (const auto& [lb, s] : order) {
                // Every later bound is at least this one: none of them can reach the best.
                if (lb > best.cd * (1 + 1e-9) + 1e-300) break;
                consider(s);
            }
        }
        best.tried = tried;
        out[g] = best;
    });
    return out;
}

double mmd_value(const std::vector<MmdMatch>& matches) {
    if (matches.empty()) return std::numeric_limits<double>::quiet_NaN();
    double sum = 0.0;
    for (const auto& m : matches) sum += m.cd;
    return sum / double(matches.size());
}

const char* part_bucket(size_t parts) {
    if (parts >= 2 && parts <= 5) return "2-5";
    if (parts >= 6 && parts <= 10) return "6-10";
    if (parts >= 11 && parts <= 15) return "11-15";
    return nullptr;
}

namespace {

BucketSummary summarise(const std::vector<const RowMetrics*>& rows) {
    BucketSummary b;
    b.n = rows.size();
    if (rows.empty()) {
        const double nan = std::numeric_limits<double>::quiet_NaN();
        b.mmd = b.cd_mean = b.cd_median = b.pa = nan;
        return b;
    }
    std::vector<double> cds;
    double mmd = 0, cd = 0, pa = 0;
    for (const RowMetrics* r : rows) {
        mmd += r->mmd_cd;
        cd += r->cd;
        pa += r->pa;
        cds.push_back(r->cd);
    }
    const double n = double(rows.size());
    b.mmd = mmd / n;
    b.cd_mean = cd / n;
    b.pa = pa / n;
    std::sort(cds.begin(), cds.end());
    const size_t m = cds.size() / 2;
    b.cd_median = cds.size() % 2 ? cds[m] : 0.5 * (cds[m - 1] + cds[m]);
    return b;
}

}  // namespace

std::vector<std::pair<std::string, BucketSummary>> summarise_buckets(const std::vector<RowMetrics>& rows) {
    std::vector<std::pair<std::string, BucketSummary>> out;
    for (const char* name : {"all", "2-5", "6-10", "11-15"}) {
        std::vector<const RowMetrics*> in;
        for (const RowMetrics& r : rows) {
            const char* b = part_bucket(r.parts);
            if (std::string(name) == "all" || (b && std::string(name) == b)) in.push_back(&r);
        }
        out.emplace_back(name, summarise(in));
    }
    return out;
}

}  // namespace cadmate
