#include "score/advantages.hpp"

#include <cmath>
#include <unordered_map>

namespace cadmate {

std::vector<double> group_advantages(const std::vector<double>& r, const RewardConfig& c) {
    const size_t k = r.size();
    std::vector<double> a(k, 0.0);
    if (k < 2) return a;
    double mean = 0;
    for (double x : r) mean += x;
    mean /= double(k);
    double ss = 0;
    for (double x : r) ss += (x - mean) * (x - mean);
    const double denom = c.std_convention == StdConvention::Unbiased ? double(k - 1) : double(k);
    const double sd = std::sqrt(ss / denom);
    // A constant group with advantage_eps = 0 (allowed: configs may ask for the bare std) has
    // nothing to normalise: every member is at the mean, so 0, not 0 / 0.
    const double scale = sd + c.advantage_eps;
    if (scale == 0.0) return a;
    for (size_t j = 0; j < k; ++j) a[j] = (r[j] - mean) / scale;
    return a;
}

std::vector<double> batch_advantages(const std::vector<std::string>& groups, const std::vector<double>& rewards,
                                     const std::vector<char>& valid, const RewardConfig& c) {
    std::unordered_map<std::string, std::vector<size_t>> members;
    std::vector<const std::string*> order;  // first-seen order keeps the result independent of hashing
    for (size_t i = 0; i < groups.size(); ++i) {
        if (!valid[i]) continue;
        auto [it, inserted] = members.try_emplace(groups[i]);
        if (inserted) order.push_back(&it->first);
        it->second.push_back(i);
    }
    std::vector<double> out(groups.size(), 0.0);
    for (const std::string* g : order) {
        const auto& idx = members[*g];
        std::vector<double> r;
        r.reserve(idx.size());
        for (size_t i : idx) r.push_back(rewards[i]);
        const auto a = group_advantages(r, c);
        for (size_t j = 0; j < idx.size(); ++j) out[idx[j]] = a[j];
    }
    return out;
}

bool passk_keep(size_t passed, size_t k) { return k >= 2 && passed >= 1 && passed + 1 <= k; }

}  // namespace cadmate
