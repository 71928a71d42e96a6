// The shared-prefix plan (model/qwen3/shared_prefix_plan.hpp) on page tables made by the
// paged cache's own forks: every row in exactly one block, a block's prefix really read
// through equal page ids by all its rows (checked position by position), and the closed
// forms of prompts forked into G samples.
#include <gtest/gtest.h>

#include <map>
#include <random>

#include "model/common/model_error.hpp"
#include "model/qwen3/paged_kv.hpp"
#include "model/qwen3/shared_prefix_plan.hpp"

using namespace cadmate;
using model::PagedKvBook;
using model::plan_shared_prefix;
using model::SharedPrefixPlan;

namespace {

// The step's tables as the CUDA forward builds them: every row's position reserved first
// (len = the position + 1), then each sequence's page list once (model::step_pages).
using Step = model::StepPages;
Step step_of(PagedKvBook& book, const std::vector<int>& seqs) {
    std::vector<int> len;
    for (int q : seqs) {
        book.append(q);
        len.push_back(book.length(q));
    }
    return model::step_pages(book, seqs, len);
}

int slot_of(const Step& s, int r, int p, int page) { return s.pages[s.page_off[r] + p / page] * page + p % page; }

// The plan's promises, checked by brute force.
void expect_valid(const SharedPrefixPlan& plan, const Step& s, int page, int rb) {
    const int R = static_cast<int>(s.len.size());
    ASSERT_EQ(plan.rows_per_block, rb);
    ASSERT_EQ(plan.block_rows.size(), static_cast<std::size_t>(plan.blocks()) * rb);
    std::vector<int> seen(R, 0);
    long long saved = 0, positions = 0;
    for (int r = 0; r < R; ++r) positions += s.len[r];
    for (int b = 0; b < plan.blocks(); ++b) {
        std::vector<int> rows;
        for (int i = 0; i < rb; ++i) {
            const int r = plan.block_rows[b * rb + i];
            if (r < 0) continue;
            ASSERT_LT(r, R);
            ++seen[r];
            rows.push_back(r);
        }
        ASSERT_FALSE(rows.empty()) << "block " << b;
        const int prefix = plan.block_prefix[b];
        for (int r : rows) {
            ASSERT_LE(prefix, s.len[r]);
            for (int p = 0; p < prefix; ++p)
                ASSERT_EQ(slot_of(s, r, p, page), slot_of(s, rows[0], p, page)) << "block " << b << " row " << r << " p " << p;
        }
        saved += static_cast<long long>(rows.size() - 1) * prefix;
    }
    for (int r = 0; r < R; ++r) EXPECT_EQ(seen[r], 1) << "row " << r;
    EXPECT_EQ(plan.shared_reads_saved, saved);
    EXPECT_EQ(plan.positions, positions);
}

}  // namespace

TEST(SharedPrefixPlan, SamplesOfAPromptShareItsFullPages) {
    // Three prompts (37, 16 and 5 tokens, page 16) forked into 5, 5 and 3 samples, one decode
    // step: the prompts' full pages (32, 16, 0 positions) are shared; the 37-token prompt's
    // partial page was copied at the fork, so 32, not 37.
    PagedKvBook book(64, 16);
    std::vector<int> seqs;
    for (const auto& [n, k] : {std::pair{37, 5}, std::pair{16, 5}, std::pair{5, 3}}) {
        const int base = book.create();
        for (int i = 0; i < n; ++i) book.append(base);
        std::vector<model::PageCopy> copies;
        seqs.push_back(base);
        for (int j = 1; j < k; ++j) seqs.push_back(book.fork(base, &copies));
    }
    const Step s = step_of(book, seqs);
    const SharedPrefixPlan plan = plan_shared_prefix(s.pages, s.page_off, s.len, 16, 8);
    expect_valid(plan, s, 16, 8);
    // Blocks: {rows 0-4, prefix 32}, {rows 5-9, prefix 16}, then the 3 samples of the short
    // prompt, which share no full page, packed into one block with prefix 0.
    ASSERT_EQ(plan.blocks(), 3);
    EXPECT_EQ(plan.block_prefix[0], 32);
    EXPECT_EQ(plan.block_prefix[1], 16);
    EXPECT_EQ(plan.block_prefix[2], 0);
    EXPECT_EQ(plan.block_rows[0 * 8 + 4], 4);
    EXPECT_EQ(plan.block_rows[0 * 8 + 5], -1);
    EXPECT_EQ(plan.block_rows[1 * 8 + 0], 5);
    EXPECT_EQ(plan.block_rows[2 * 8 + 2], 12);
    EXPECT_EQ(plan.shared_reads_saved, 4 * 32 + 4 * 16);
}

TEST(SharedPrefixPlan, LargeGroupsFillBlocksAndLoneRowsArePooled) {
    // 19 samples of one 40-token prompt with 8 rows a block: 8 + 8 + 3 (the 3 still share);
    // 17 samples: 8 + 8 + a lone row, which joins the unrelated rows' pool.
    PagedKvBook book(256, 8);
    std::vector<int> seqs;
    for (const int k : {19, 17}) {
        const int base = book.create();
        for (int i = 0; i < 40; ++i) book.append(base);
        std::vector<model::PageCopy> copies;
        seqs.push_back(base);
        for (int j = 1; j < k; ++j) seqs.push_back(book.fork(base, &copies));
    }
    for (int i = 0; i < 3; ++i) {  // three unrelated sequences
        seqs.push_back(book.create());
        for (int t = 0; t < 9; ++t) book.append(seqs.back());
    }
    const Step s = step_of(book, seqs);
    const SharedPrefixPlan plan = plan_shared_prefix(s.pages, s.page_off, s.len, 8, 8);
    expect_valid(plan, s, 8, 8);
    std::map<int, int> blocks_by_prefix;  // prefix -> blocks
    int pooled_rows = 0;
    for (int b = 0; b < plan.blocks(); ++b) {
        ++blocks_by_prefix[plan.block_prefix[b]];
        if (plan.block_prefix[b] == 0)
            for (int i = 0; i < 8; ++i) pooled_rows += plan.block_rows[b * 8 + i] >= 0;
    }
    EXPECT_EQ(blocks_by_prefix[40], 5);  // 8, 8, 3 and 8, 8
    EXPECT_EQ(blocks_by_prefix[0], 1);   // the lone sample + the 3 unrelated rows
    EXPECT_EQ(pooled_rows, 4);
    EXPECT_EQ(plan.shared_reads_saved, (7 + 7 + 2 + 7 + 7) * 40LL);
}

TEST(SharedPrefixPlan, PrefillRowsOfOneSequenceShareUpToTheShortestRow) {
    // A prefill chunk: rows at positions 0..20 of one sequence (page 4). A block of 8
    // consecutive rows reads positions [0, its first row's length) once.
    PagedKvBook book(16, 4);
    const int q = book.create();
    std::vector<int> seqs(21, q);
    const Step c = step_of(book, seqs);  // row r sees positions [0, r + 1)
    const SharedPrefixPlan plan = plan_shared_prefix(c.pages, c.page_off, c.len, 4, 8);
    expect_valid(plan, c, 4, 8);
    ASSERT_EQ(plan.blocks(), 3);
    EXPECT_EQ(plan.block_prefix[0], 1);
    EXPECT_EQ(plan.block_prefix[1], 9);
    EXPECT_EQ(plan.block_prefix[2], 17);
}

TEST(SharedPrefixPlan, RandomForestsOfForksKeepEveryPromise) {
    // Forks of forks at random lengths and page sizes, rows in random order, some sequences
    // appearing in several rows (prefill-like), rows a block from 1 to 32.
    std::mt19937 rng(7);
    for (int trial = 0; trial < 200; ++trial) {
        const int page = 1 + static_cast<int>(rng() % 9), rb = 1 << (rng() % 6);
        PagedKvBook book(4096, page);
        std::vector<int> live;
        for (int i = 0; i < 1 + static_cast<int>(rng() % 4); ++i) live.push_back(book.create());
        for (int op = 0; op < 60; ++op) {
            const int q = live[rng() % live.size()];
            if (rng() % 4 == 0) {
                std::vector<model::PageCopy> copies;
                live.push_back(book.fork(q, &copies));
            } else {
                for (int t = 0; t < 1 + static_cast<int>(rng() % 7); ++t) book.append(q);
            }
        }
        std::vector<int> seqs = live;
        for (int i = 0; i < 5; ++i) seqs.push_back(live[rng() % live.size()]);
        std::shuffle(seqs.begin(), seqs.end(), rng);
        const Step s = step_of(book, seqs);
        const SharedPrefixPlan plan = plan_shared_prefix(s.pages, s.page_off, s.len, page, rb);
        expect_valid(plan, s, page, rb);
        if (HasFatalFailure()) return;
    }
}

TEST(SharedPrefixPlan, BadTablesAreErrors) {
    const std::vector<int> pages = {0, 1};
    EXPECT_THROW(plan_shared_prefix(pages, {0}, {9}, 4, 8), model::ModelError);   // 3 pages needed, 2 there
    EXPECT_THROW(plan_shared_prefix(pages, {0, 1}, {4}, 4, 8), model::ModelError);  // one offset too many
    EXPECT_THROW(plan_shared_prefix(pages, {0}, {4}, 0, 8), model::ModelError);
    EXPECT_THROW(plan_shared_prefix(pages, {0}, {4}, 4, 0), model::ModelError);
    EXPECT_NO_THROW(plan_shared_prefix(pages, {1}, {4}, 4, 8));
    PagedKvBook book(4, 4);
    const int q = book.create();
    EXPECT_THROW(model::step_pages(book, {q, q}, {1}), model::ModelError);  // a length a row
}
