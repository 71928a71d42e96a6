#include "model/qwen3/shared_prefix_plan.hpp"

#include <algorithm>
#include <numeric>
#include <string>

#include "model/common/model_error.hpp"

namespace cadmate::model {
namespace {

struct RowPages {
    const int* first = nullptr;
    int count = 0;  // pages the row's length reaches
};

// Positions every row of `rows` reads through the same page ids: the longest run of equal
// leading pages, as positions, capped at the shortest row.
int common_prefix(const std::vector<RowPages>& rp, const std::vector<int>& len, const std::vector<int>& rows,
                  int page_size) {
    const RowPages& a = rp[static_cast<std::size_t>(rows[0])];
    int pages = a.count, shortest = len[static_cast<std::size_t>(rows[0])];
    for (std::size_t i = 1; i < rows.size(); ++i) {
        const RowPages& b = rp[static_cast<std::size_t>(rows[i])];
        int k = 0;
        while (k < std::min(pages, b.count) && a.first[k] == b.first[k]) ++k;
        pages = k;
        shortest = std::min(shortest, len[static_cast<std::size_t>(rows[i])]);
    }
    return std::min(pages * page_size, shortest);
}

}  // namespace

SharedPrefixPlan plan_shared_prefix(const std::vector<int>& pages, const std::vector<int>& page_off,
                                    const std::vector<int>& len, int page_size, int rows_per_block) {
    if (page_size < 1 || rows_per_block < 1)
        throw ModelError("shared-prefix plan: page size and rows a block must be >= 1");
    if (page_off.size() != len.size()) throw ModelError("shared-prefix plan: one page offset and one length a row");
    const int R = static_cast<int>(len.size());
    std::vector<RowPages> rp(static_cast<std::size_t>(R));
    SharedPrefixPlan plan;
    plan.rows_per_block = rows_per_block;
    for (int r = 0; r < R; ++r) {
        const int n = len[static_cast<std::size_t>(r)], off = page_off[static_cast<std::size_t>(r)];
        const int count = n <= 0 ? 0 : (n - 1) / page_size + 1;
        if (n < 0 || off < 0 || static_cast<std::size_t>(off) + static_cast<std::size_t>(count) > pages.size())
            throw ModelError("shared-prefix plan: row " + std::to_string(r) + "'s pages run past the page table");
        rp[static_cast<std::size_t>(r)] = {pages.data() + off, count};
        plan.positions += n;
    }
    // Groups: rows with the same first page, in row order within a group.
    std::vector<int> order(static_cast<std::size_t>(R));
    std::iota(order.begin(), order.end(), 0);
    auto first_page = [&](int r) {
        const RowPages& p = rp[static_cast<std::size_t>(r)];
        return p.count ? p.first[0] : -1 - r;  // a row without pages shares nothing
    };
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return first_page(a) < first_page(b); });

    auto add_block = [&](const std::vector<int>& rows, int prefix) {
        for (int i = 0; i < rows_per_block; ++i)
            plan.block_rows.push_back(i < static_cast<int>(rows.size()) ? rows[static_cast<std::size_t>(i)] : -1);
        plan.block_prefix.push_back(prefix);
        plan.shared_reads_saved += static_cast<long long>(rows.size() - 1) * prefix;
    };
    std::vector<int> unshared;  // rows of no block with a prefix, packed at the end
    for (std::size_t g0 = 0; g0 < order.size();) {
        std::size_t g1 = g0 + 1;
        while (g1 < order.size() && first_page(order[g1]) == first_page(order[g0])) ++g1;
        for (std::size_t c0 = g0; c0 < g1; c0 += static_cast<std::size_t>(rows_per_block)) {
            const std::size_t c1 = std::min(g1, c0 + static_cast<std::size_t>(rows_per_block));
            const std::vector<int> rows(order.begin() + static_cast<long>(c0), order.begin() + static_cast<long>(c1));
            const int prefix = rows.size() > 1 ? common_prefix(rp, len, rows, page_size) : 0;
            if (prefix > 0)
                add_block(rows, prefix);
            else
                unshared.insert(unshared.end(), rows.begin(), rows.end());
        }
        g0 = g1;
    }
    for (std::size_t c0 = 0; c0 < unshared.size(); c0 += static_cast<std::size_t>(rows_per_block)) {
        const std::size_t c1 = std::min(unshared.size(), c0 + static_cast<std::size_t>(rows_per_block));
        add_block(std::vector<int>(unshared.begin() + static_cast<long>(c0), unshared.begin() + static_cast<long>(c1)), 0);
    }
    return plan;
}

}  // namespace cadmate::model
