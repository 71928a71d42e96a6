// A bounded LRU cache of device-resident data keyed by a string (an assembly id, with what
// else the data depends on appended by the caller): surface samples for the metrics, BVHs
// for the sweep. Each entry is held by shared_ptr with the byte size its owner reports;
// inserting evicts least-recently-used entries until the total is back under the bound.
// Eviction only drops the cache's reference: a batch still holding an entry keeps it alive
// (and its memory in use) until it is done, so the bound is on what is kept between
// batches, not on a batch's peak. An entry larger than the whole bound is handed back but
// not kept. Thread-safe (one mutex); the values themselves are immutable once cached.
#pragma once

#include <cstddef>
#include <list>
#include <memory>
#include <mutex>
#include <string>
#include <unordered_map>
#include <utility>

namespace cadmate {

template <class Value>
class DeviceCache {
public:
    using Ptr = std::shared_ptr<const Value>;

    explicit DeviceCache(size_t max_bytes) : max_bytes_(max_bytes) {}

    // The entry, marked most recently used; nullptr (a miss) when absent.
    Ptr find(const std::string& key) {
        std::lock_guard<std::mutex> lock(mutex_);
        auto it = index_.find(key);
        if (it == index_.end()) {
            ++misses_;
            return nullptr;
        }
        ++hits_;
        order_.splice(order_.begin(), order_, it->second);
        return it->second->value;
    }

    // Stores (or replaces) an entry of `bytes` and evicts the least recently used others
    // until the total fits the bound; returns `value`.
    Ptr insert(const std::string& key, Ptr value, size_t bytes) {
        std::lock_guard<std::mutex> lock(mutex_);
        if (auto it = index_.find(key); it != index_.end()) erase(it);
        if (bytes > max_bytes_) return value;  // would evict everything and still not fit
        order_.push_front(Entry{key, value, bytes});
        index_[key] = order_.begin();
        bytes_ += bytes;
        while (bytes_ > max_bytes_) {
            ++evictions_;
            erase(index_.find(order_.back().key));
        }
        return value;
    }

    // find(key), else make() -> std::pair<Ptr, size_t bytes> and insert. `make` runs
    // outside the lock (an upload can be slow); two threads missing the same key may both
    // make it, the later insert wins.
    template <class Make>
    Ptr get_or_make(const std::string& key, Make&& make) {
        if (Ptr p = find(key)) return p;
        auto [value, bytes] = make();
        return insert(key, std::move(value), bytes);
    }

    size_t bytes() const { std::lock_guard<std::mutex> l(mutex_); return bytes_; }
    size_t size() const { std::lock_guard<std::mutex> l(mutex_); return index_.size(); }
    size_t max_bytes() const { return max_bytes_; }
    size_t hits() const { std::lock_guard<std::mutex> l(mutex_); return hits_; }
    size_t misses() const { std::lock_guard<std::mutex> l(mutex_); return misses_; }
    size_t evictions() const { std::lock_guard<std::mutex> l(mutex_); return evictions_; }
    bool contains(const std::string& key) const {
        std::lock_guard<std::mutex> l(mutex_);
        return index_.count(key) != 0;
    }

private:
    struct Entry {
        std::string key;
        Ptr value;
        size_t bytes;
    };
    using Iter = typename std::list<Entry>::iterator;

    void erase(typename std::unordered_map<std::string, Iter>::iterator it) {
        bytes_ -= it->second->bytes;
        order_.erase(it->second);
        index_.erase(it);
    }

    mutable std::mutex mutex_;
    size_t max_bytes_;
    size_t bytes_ = 0, hits_ = 0, misses_ = 0, evictions_ = 0;
    std::list<Entry> order_;  // most recently used first
    std::unordered_map<std::string, Iter> index_;
};

}  // namespace cadmate
