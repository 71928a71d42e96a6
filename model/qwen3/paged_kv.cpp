#include "model/qwen3/paged_kv.hpp"

#include <map>
#include <string>

#include "model/common/model_error.hpp"

namespace cadmate::model {

PagedKvBook::PagedKvBook(int num_pages, int page_size) : page_size_(page_size) {
    if (num_pages < 1 || page_size < 1) throw ModelError("paged KV cache: need at least one page of one slot");
    refs_.assign(static_cast<std::size_t>(num_pages), 0);
    // Lowest page ids first (pop from the back).
    for (int p = num_pages - 1; p >= 0; --p) free_.push_back(p);
}

const PagedKvBook::Seq& PagedKvBook::get(int seq) const {
    if (seq < 0 || seq >= static_cast<int>(seqs_.size()) || !seqs_[static_cast<std::size_t>(seq)].alive)
        throw ModelError("paged KV cache: no live sequence " + std::to_string(seq));
    return seqs_[static_cast<std::size_t>(seq)];
}
PagedKvBook::Seq& PagedKvBook::get(int seq) { return const_cast<Seq&>(static_cast<const PagedKvBook*>(this)->get(seq)); }

bool PagedKvBook::alive(int seq) const {
    return seq >= 0 && seq < static_cast<int>(seqs_.size()) && seqs_[static_cast<std::size_t>(seq)].alive;
}
int PagedKvBook::length(int seq) const { return get(seq).length; }
const std::vector<int>& PagedKvBook::pages(int seq) const { return get(seq).pages; }

int PagedKvBook::take_page() {
    if (free_.empty())
        throw ModelError("paged KV cache exhausted (" + std::to_string(num_pages()) + " pages of " +
                         std::to_string(page_size_) + " tokens): fewer sequences or a larger cache");
    const int p = free_.back();
    free_.pop_back();
    refs_[static_cast<std::size_t>(p)] = 1;
    return p;
}

void PagedKvBook::drop_page(int page) {
    int& r = refs_[static_cast<std::size_t>(page)];
    if (--r == 0) free_.push_back(page);
}

int PagedKvBook::create() {
    int id;
    if (!free_seqs_.empty()) {
        id = free_seqs_.back();
        free_seqs_.pop_back();
    } else {
        id = static_cast<int>(seqs_.size());
        seqs_.emplace_back();
    }
    Seq& s = seqs_[static_cast<std::size_t>(id)];
    s.alive = true;
    s.length = 0;
    s.pages.clear();
    return id;
}

int PagedKvBook::fork(int seq, std::vector<PageCopy>* copies) {
    const Seq parent = get(seq);  // copy: create() may reallocate seqs_
    const int child = create();
    Seq& c = seqs_[static_cast<std::size_t>(child)];
    c.length = parent.length;
    const int full = parent.length / page_size_, rest = parent.length % page_size_;
    for (int i = 0; i < full; ++i) {
        const int p = parent.pages[static_cast<std::size_t>(i)];
        ++refs_[static_cast<std::size_t>(p)];
        c.pages.push_back(p);
    }
    if (rest > 0) {
        int dst;
        try {
            dst = take_page();
        } catch (...) {
            release(child);
            throw;
        }
        c.pages.push_back(dst);
        copies->push_back({parent.pages[static_cast<std::size_t>(full)], dst, rest});
    }
    return child;
}

void PagedKvBook::release(int seq) {
    Seq& s = get(seq);
    for (const int p : s.pages) drop_page(p);
    s.pages.clear();
    s.alive = false;
    s.length = 0;
    free_seqs_.push_back(seq);
}

int PagedKvBook::append(int seq) {
    Seq& s = get(seq);
    const int offset = s.length % page_size_;
    if (offset == 0) s.pages.push_back(take_page());
    const int page = s.pages.back();
    ++s.length;
    return page * page_size_ + offset;
}

void PagedKvBook::truncate(int seq, int length) {
    Seq& s = get(seq);
    if (length < 0 || length > s.length) throw ModelError("paged KV cache: bad truncate length");
    s.length = length;
    const std::size_t keep = static_cast<std::size_t>((length + page_size_ - 1) / page_size_);
    while (s.pages.size() > keep) {
        drop_page(s.pages.back());
        s.pages.pop_back();
    }
}

StepPages step_pages(const PagedKvBook& book, const std::vector<int>& seqs, const std::vector<int>& len) {
    if (seqs.size() != len.size()) throw ModelError("step_pages: one length a row");
    StepPages s;
    s.len = len;
    std::map<int, int> off;  // sequence -> where its page list starts
    for (const int q : seqs) {
        auto it = off.find(q);
        if (it == off.end()) {
            it = off.emplace(q, static_cast<int>(s.pages.size())).first;
            const auto& p = book.pages(q);
            s.pages.insert(s.pages.end(), p.begin(), p.end());
        }
        s.page_off.push_back(it->second);
    }
    return s;
}

}  // namespace cadmate::model
