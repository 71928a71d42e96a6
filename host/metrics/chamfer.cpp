// Chamfer distance with nanoflann k-d trees (header-only, Debian libnanoflann-dev) and
// cluster boxes for lower bounds; see chamfer.hpp.
#include "metrics/chamfer.hpp"

#include <nanoflann.hpp>

#include <algorithm>
#include <stdexcept>

namespace cadmate {
namespace {

struct CloudAdaptor {
    const Cloud* pts = nullptr;
    size_t kdtree_get_point_count() const { return pts->size(); }
    float kdtree_get_pt(uint32_t i, size_t dim) const { return (*pts)[i][int(dim)]; }
    template <class Box>
    bool kdtree_get_bbox(Box&) const { return false; }  // let nanoflann compute it
};

using Tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, CloudAdaptor, float, uint32_t>,
                                                 CloudAdaptor, 3, uint32_t>;

// nanoflann's leaf size; the fine clusters (the exact sums go cluster by cluster, each
// with its box bound) and the coarse ones (the cheap bound that orders and skips MMD
// candidates). bench_chamfer measured them (docs/metrics.md).
constexpr size_t kLeafSize = 16;
constexpr size_t kClusterSize = 64;
constexpr size_t kCoarseSize = 512;

// Lower bounds are shrunk by this much: float-rounded squared distances (box gaps and
// nanoflann's point distances alike) are within ~4e-7 of the exact ones, so a shrunk box
// bound never exceeds a computed distance.
constexpr double kBoundShrink = 1.0 - 1e-5;
// A candidate is dropped only when proven above bound * (1 + kDropMargin): the double sums
// of the proof and of the full CD round differently, by far less than this.
constexpr double kDropMargin = 1e-9;

// The squared distance exactly as nanoflann's L2_Simple_Adaptor computes it.
inline float dist_sq(const Eigen::Vector3f& a, const Eigen::Vector3f& b) {
    float r = 0.0f;
    for (int k = 0; k < 3; ++k) {
        const float d = a[k] - b[k];
        r += d * d;
    }
    return r;
}

// Nearest-neighbour result seeded with a known point's distance (any point bounds the
// nearest one, so the search stays exact and prunes from the start).
struct Nearest {
    float best;
    uint32_t index;
    size_t size() const { return 1; }
    bool full() const { return true; }
    bool addPoint(float d, uint32_t i) {
        if (d < best) best = d, index = i;
        return true;
    }
    float worstDist() const { return best; }
};

// Axis-aligned boxes with their point counts, one array per coordinate so the box-to-box
// loops vectorise.
struct BoxSet {
    std::vector<float> lx, ly, lz, hx, hy, hz;
    std::vector<double> count;
    void add(const Eigen::Vector3f& lo, const Eigen::Vector3f& hi, size_t n) {
        lx.push_back(lo.x()), ly.push_back(lo.y()), lz.push_back(lo.z());
        hx.push_back(hi.x()), hy.push_back(hi.y()), hz.push_back(hi.z());
        count.push_back(double(n));
    }
    size_t size() const { return count.size(); }
};

}  // namespace

struct CloudIndex::Impl {
    Cloud points;                       // cluster order
    std::vector<uint32_t> cluster_end;  // fine cluster c is [end[c-1], end[c])
    BoxSet fine, coarse;
    CloudAdaptor adaptor;
    std::unique_ptr<Tree> tree;

    struct Tagged {
        Eigen::Vector3f p;
        uint32_t index;
    };

    explicit Impl(const Cloud& input) {
        // Median splits along the box's longest axis, under a strict total order
        // (coordinate, then input position), then each cluster in input order: the
        // clusters and their order depend on the points only, not on the library's
        // nth_element. Points travel with their input position in one array, so the
        // selection reads memory in order.
        std::vector<Tagged> t(input.size());
        for (size_t i = 0; i < input.size(); ++i) t[i] = {input[i], uint32_t(i)};
        split(t, 0, t.size(), false);
        points.reserve(input.size());
        for (const Tagged& p : t) points.push_back(p.p);
        adaptor.pts = &points;
        tree = std::make_unique<Tree>(3, adaptor, nanoflann::KDTreeSingleIndexAdaptorParams(kLeafSize));
    }

    void split(std::vector<Tagged>& t, size_t b, size_t e, bool in_coarse) {
        if (e == b) return;
        Eigen::Vector3f lo = t[b].p, hi = t[b].p;
        for (size_t i = b; i < e; ++i) {
            lo = lo.cwiseMin(t[i].p);
            hi = hi.cwiseMax(t[i].p);
        }
        if (!in_coarse && e - b <= kCoarseSize) {
            coarse.add(lo, hi, e - b);
            in_coarse = true;
        }
        const auto first = t.begin() + long(b), last = t.begin() + long(e);
        if (e - b <= kClusterSize) {
            std::sort(first, last, [](const Tagged& u, const Tagged& v) { return u.index < v.index; });
            cluster_end.push_back(uint32_t(e));
            fine.add(lo, hi, e - b);
            return;
        }
        int axis = 0;
        const Eigen::Vector3f ext = hi - lo;
        for (int k = 1; k < 3; ++k)
            if (ext[k] > ext[axis]) axis = k;
        const size_t mid = b + (e - b) / 2;
        std::nth_element(first, t.begin() + long(mid), last, [axis](const Tagged& u, const Tagged& v) {
            return u.p[axis] < v.p[axis] || (u.p[axis] == v.p[axis] && u.index < v.index);
        });
        split(t, b, mid, in_coarse);
        split(t, mid, e, in_coarse);
    }

    float nearest(const Eigen::Vector3f& q, uint32_t& guess) const {
        Nearest r{dist_sq(q, points[guess]), guess};
        tree->findNeighbors(r, q.data(), nanoflann::SearchParams());
        guess = r.index;
        return r.best;
    }
};

CloudIndex::CloudIndex(const Cloud& points) : impl_(std::make_unique<Impl>(points)) {}
CloudIndex::CloudIndex(CloudIndex&&) noexcept = default;
CloudIndex& CloudIndex::operator=(CloudIndex&&) noexcept = default;
CloudIndex::~CloudIndex() = default;

const Cloud& CloudIndex::points() const { return impl_->points; }
size_t CloudIndex::size() const { return impl_->points.size(); }

float CloudIndex::nearest_sq(const Eigen::Vector3f& q) const {
    if (impl_->points.empty()) return std::numeric_limits<float>::infinity();
    uint32_t guess = 0;
    return impl_->nearest(q, guess);
}

namespace {

// Per box of `a`, the squared distance to the nearest box of `b` (row), and per box of `b`
// to the nearest of `a` (col): one pass over the box-to-box matrix, in float, a row at a
// time with Eigen arrays (SIMD; max, min and the per-element sums are exact the same way
// on any width).
void nearest_boxes(const BoxSet& a, const BoxSet& b, std::vector<float>& row, std::vector<float>& col) {
    using Arr = Eigen::Map<const Eigen::ArrayXf>;
    const Eigen::Index mb = Eigen::Index(b.size());
    const Arr blx(b.lx.data(), mb), bly(b.ly.data(), mb), blz(b.lz.data(), mb);
    const Arr bhx(b.hx.data(), mb), bhy(b.hy.data(), mb), bhz(b.hz.data(), mb);
    row.assign(a.size(), std::numeric_limits<float>::infinity());
    col.assign(b.size(), std::numeric_limits<float>::infinity());
    Eigen::Map<Eigen::ArrayXf> c(col.data(), mb);
    Eigen::ArrayXf d(mb);
    for (size_t i = 0; i < a.size(); ++i) {
        d = (a.lx[i] - bhx).max(blx - a.hx[i]).max(0.0f).square() +
            (a.ly[i] - bhy).max(bly - a.hy[i]).max(0.0f).square() +
            (a.lz[i] - bhz).max(blz - a.hz[i]).max(0.0f).square();
        c = c.min(d);
        row[i] = d.minCoeff();
    }
}

// Sum over boxes of count x nearest box distance, shrunk; `rest` (optional) gets the suffix
// sums (rest[k] = the bound of boxes k, k+1, ...).
double bound_sum(const BoxSet& s, const std::vector<float>& m, std::vector<double>* rest) {
    double sum = 0.0;
    if (rest) rest->assign(m.size() + 1, 0.0);
    for (size_t k = m.size(); k-- > 0;) {
        sum += s.count[k] * double(m[k]) * kBoundShrink;
        if (rest) (*rest)[k] = sum;
    }
    return sum;
}

// Sum over a's points of the nearest squared distance in b, cluster by cluster; when
// `rest` is given, stops (returns +inf) once (sum + rest of a's bound) / n + tail > limit.
double directed_sum(const CloudIndex::Impl& a, const CloudIndex::Impl& b, const std::vector<double>* rest,
                    double tail, double limit) {
    const double n = double(a.points.size());
    double sum = 0.0;
    uint32_t guess = 0;
    size_t i = 0;
    for (size_t c = 0; c < a.cluster_end.size(); ++c) {
        for (; i < a.cluster_end[c]; ++i) sum += b.nearest(a.points[i], guess);
        if (rest && (sum + (*rest)[c + 1]) / n + tail > limit) return kNoBound;
    }
    return sum;
}

void require_points(const CloudIndex& x, const CloudIndex& y) {
    if (x.size() == 0 || y.size() == 0) throw std::invalid_argument("chamfer distance: empty point cloud");
}

}  // namespace

double chamfer_lower_bound(const CloudIndex& x, const CloudIndex& y) {
    require_points(x, y);
    const auto& a = x.impl();
    const auto& b = y.impl();
    std::vector<float> row, col;
    nearest_boxes(a.coarse, b.coarse, row, col);
    return bound_sum(a.coarse, row, nullptr) / double(a.points.size()) +
           bound_sum(b.coarse, col, nullptr) / double(b.points.size());
}

double chamfer_distance_bounded(const CloudIndex& x, const CloudIndex& y, double bound) {
    require_points(x, y);
    const auto& a = x.impl();
    const auto& b = y.impl();
    const double nx = double(a.points.size()), ny = double(b.points.size());
    double fwd, bwd;
    if (bound == kNoBound) {
        fwd = directed_sum(a, b, nullptr, 0, 0) / nx;
        bwd = directed_sum(b, a, nullptr, 0, 0) / ny;
    } else {
        // Prove CD > bound from the fine boxes first, then from exact sums plus the box
        // bound of what is not summed yet.
        const double limit = bound * (1 + kDropMargin) + 1e-300;
        std::vector<float> row, col;
        nearest_boxes(a.fine, b.fine, row, col);
        std::vector<double> rest_a, rest_b;
        const double lb_a = bound_sum(a.fine, row, &rest_a) / nx;
        const double lb_b = bound_sum(b.fine, col, &rest_b) / ny;
        if (lb_a + lb_b > limit) return kNoBound;
        const double sa = directed_sum(a, b, &rest_a, lb_b, limit);
        if (sa == kNoBound) return kNoBound;
        fwd = sa / nx;
        const double sb = directed_sum(b, a, &rest_b, fwd, limit);
        if (sb == kNoBound) return kNoBound;
        bwd = sb / ny;
    }
    const double cd = fwd + bwd;
    return cd > bound ? kNoBound : cd;
}

double chamfer_distance(const CloudIndex& x, const CloudIndex& y) { return chamfer_distance_bounded(x, y, kNoBound); }

double chamfer_distance(const Cloud& x, const Cloud& y) { return chamfer_distance(CloudIndex(x), CloudIndex(y)); }

}  // namespace cadmate
