// Which rows of a decode step read the same prompt pages, so attention can read them once.
//
// G samples forked from one prompt share the prompt's full pages (paged_kv.hpp): in a step
// of rows x positions the rows of one prompt look up the SAME page ids for their first
// positions. The CUDA shared-prefix attention (kernels/model/lm_attention_shared.cu) gives
// a block up to `rows_per_block` rows and reads the block's common prefix once for all of
// them; this plan decides which rows go together and how long each block's prefix is.
// Pure host code (tested on the CPU, tests/test_shared_prefix_plan.cpp).
#pragma once

#include <vector>

namespace cadmate::model {

struct SharedPrefixPlan {
    int rows_per_block = 0;
    // [blocks][rows_per_block] row indices; -1 pads a block with fewer rows.
    std::vector<int> block_rows;
    // [blocks] positions [0, prefix) every row of the block reads through the same page ids:
    // <= the common leading pages x page size and <= every row's length; 0 for a block of
    // unrelated rows. (Prefill rows of one sequence share all pages: their prefix is the
    // block's shortest row.)
    std::vector<int> block_prefix;
    long long shared_reads_saved = 0;  // sum over blocks of (rows - 1) x prefix
    long long positions = 0;           // sum of the rows' lengths

    int blocks() const { return static_cast<int>(block_prefix.size()); }
};

// Rows r = 0..rows-1 read positions [0, len[r]) through pages[page_off[r] + p / page_size].
// Rows whose page lists start with the same page id are one group (sorted by first page,
// order kept within a group); a group fills blocks of rows_per_block; what is left of each
// group (under a full block) keeps a block of its own when it shares a prefix, and rows that
// share nothing are packed together into blocks with prefix 0. Every row is in exactly one
// block. The common prefix of a block is its rows' longest run of equal leading page ids.
SharedPrefixPlan plan_shared_prefix(const std::vector<int>& pages, const std::vector<int>& page_off,
                                    const std::vector<int>& len, int page_size, int rows_per_block);

}  // namespace cadmate::model
