// Host-side bookkeeping of a paged key/value cache (the CUDA forward's; vLLM's idea): the
// device holds a pool of pages of `page_size` token slots; each sequence is a list of pages.
// A fork shares the parent's full pages (reference counted, never written again: writes only
// go to positions >= length) and gets its own copy of a partly filled last page, so G samples
// of one prompt keep ONE copy of the prompt's keys and values. Pure bookkeeping: the device
// copies a fork asks for are returned to the caller.
#pragma once

#include <vector>

namespace cadmate::model {

struct PageCopy {
    int src = 0, dst = 0, slots = 0;  // copy the first `slots` slots of page src into page dst
};

class PagedKvBook {
public:
    PagedKvBook(int num_pages, int page_size);

    int page_size() const { return page_size_; }
    int num_pages() const { return static_cast<int>(refs_.size()); }
    int free_pages() const { return static_cast<int>(free_.size()); }
    int refcount(int page) const { return refs_.at(static_cast<std::size_t>(page)); }

    int create();                                     // a new empty sequence
    int fork(int seq, std::vector<PageCopy>* copies);  // a child with the same tokens
    void release(int seq);                            // frees its pages (shared ones when last)
    bool alive(int seq) const;
    int length(int seq) const;
    const std::vector<int>& pages(int seq) const;
    // Reserves the slot of position length(seq) and advances the length; returns the slot
    // index (page * page_size + offset). Throws ModelError when the pool is exhausted.
    int append(int seq);
    // Undoes appends (used when a forward fails mid-way) down to `length`.
    void truncate(int seq, int length);

private:
    struct Seq {
        bool alive = false;
        int length = 0;
        std::vector<int> pages;
    };
    int take_page();
    void drop_page(int page);
    const Seq& get(int seq) const;
    Seq& get(int seq);

    int page_size_;
    std::vector<int> refs_, free_;
    std::vector<Seq> seqs_;
    std::vector<int> free_seqs_;
};

// A step's page tables as the CUDA attention reads them: row i reads positions [0, len[i])
// of sequence seqs[i] through pages[page_off[i] + p / page_size]; each sequence's page list
// is in `pages` once, in the order the rows first name it (tests and benchmarks build steps
// with it; the forward builds its chunks' tables the same way).
struct StepPages {
    std::vector<int> pages, page_off, len;
};
StepPages step_pages(const PagedKvBook& book, const std::vector<int>& seqs, const std::vector<int>& len);

}  // namespace cadmate::model
