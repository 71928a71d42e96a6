// Per-sequence key/value cache of the CPU forward: per layer, [position][kv head][head_dim]
// floats. Copying a cache is how G samples share one prompt's prefill.
#pragma once

#include <algorithm>
#include <vector>

#include "model/checkpoint/qwen3_config.hpp"

namespace cadmate::model {

class KVCache {
public:
    explicit KVCache(const Qwen3Config& c)
        : layers_(c.num_hidden_layers), stride_(c.num_key_value_heads * c.head_dim),
          k_(static_cast<std::size_t>(layers_)), v_(static_cast<std::size_t>(layers_)) {}

    int length() const { return len_; }
    void set_length(int n) { len_ = n; }
    // Makes room for positions [0, n): call before writing position n-1 (not thread-safe).
    void reserve(int n) {
        if (n <= cap_) return;
        cap_ = std::max(n, cap_ * 2);
        for (int l = 0; l < layers_; ++l) {
            k_[static_cast<std::size_t>(l)].resize(static_cast<std::size_t>(cap_) * static_cast<std::size_t>(stride_));
            v_[static_cast<std::size_t>(l)].resize(static_cast<std::size_t>(cap_) * static_cast<std::size_t>(stride_));
        }
    }
    float* k(int layer, int pos) { return k_[static_cast<std::size_t>(layer)].data() + static_cast<std::size_t>(pos) * static_cast<std::size_t>(stride_); }
    float* v(int layer, int pos) { return v_[static_cast<std::size_t>(layer)].data() + static_cast<std::size_t>(pos) * static_cast<std::size_t>(stride_); }

private:
    int layers_, stride_;
    int len_ = 0, cap_ = 0;
    std::vector<std::vector<float>> k_, v_;
};

}  // namespace cadmate::model
