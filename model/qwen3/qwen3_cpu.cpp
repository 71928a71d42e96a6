#include "model/qwen3/qwen3_cpu.hpp"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "model/common/model_error.hpp"
#include "model/qwen3/kernels.hpp"

namespace cadmate::model {

Qwen3Cpu::Qwen3Cpu(Qwen3Weights weights)
    : w_(std::move(weights)), inv_freq_(cpu::rope_inv_freq(w_.config.head_dim, w_.config.rope_theta)) {
    const auto& ms = w_.config.mrope_section;
    if (ms.empty()) return;
    if (ms.size() != 3 || ms[0] < 0 || ms[1] < 0 || ms[2] < 0 || ms[0] + ms[1] + ms[2] != w_.config.head_dim / 2)
        throw ModelError("mrope_section must be 3 non-negative ints summing to head_dim / 2 = " +
                         std::to_string(w_.config.head_dim / 2));
    mrope_ = true;
    mrope_section_ = {ms[0], ms[1], ms[2]};
}

namespace {
void check_token(int t, int vocab) {
    if (t < 0 || t >= vocab)
        throw ModelError("token id " + std::to_string(t) + " outside the model's vocab [0, " + std::to_string(vocab) + ")");
}
}  // namespace

std::vector<float> Qwen3Cpu::prefill(KVCache& cache, std::span<const int> tokens, bool all_logits) const {
    if (tokens.empty()) throw ModelError("prefill: no tokens");
    std::vector<ForwardRow> rows;
    std::vector<int> out;
    for (std::size_t i = 0; i < tokens.size(); ++i) {
        check_token(tokens[i], w_.config.vocab_size);
        const int p = cache.length() + static_cast<int>(i);
        rows.push_back({&cache, p, {p, p, p}, tokens[i], nullptr});
        if (all_logits || i + 1 == tokens.size()) out.push_back(static_cast<int>(i));
    }
    return run(rows, out, nullptr);
}

std::vector<float> Qwen3Cpu::decode(std::span<KVCache* const> caches, std::span<const int> tokens) const {
    if (caches.size() != tokens.size()) throw ModelError("decode: one token per sequence");
    std::set<const KVCache*> seen;
    std::vector<ForwardRow> rows;
    std::vector<int> out;
    for (std::size_t i = 0; i < caches.size(); ++i) {
        if (!seen.insert(caches[i]).second) throw ModelError("decode: a sequence appears twice in one step");
        check_token(tokens[i], w_.config.vocab_size);
        const int p = caches[i]->length();
        rows.push_back({caches[i], p, {p, p, p}, tokens[i], nullptr});
        out.push_back(static_cast<int>(i));
    }
    return run(rows, out, nullptr);
}

std::vector<float> Qwen3Cpu::forward(std::span<const ForwardRow> rows, std::span<const int> out_rows,
                                     const DeepstackInput* deepstack) const {
    if (rows.empty()) throw ModelError("forward: no rows");
    const int R = static_cast<int>(rows.size());
    std::map<const KVCache*, int> next;  // each cache's next free slot as the rows take them
    for (int r = 0; r < R; ++r) {
        const ForwardRow& row = rows[static_cast<std::size_t>(r)];
        if (!row.cache) throw ModelError("forward: row " + std::to_string(r) + " has no cache");
        auto it = next.try_emplace(row.cache, row.cache->length()).first;
        if (row.slot != it->second)
            throw ModelError("forward: row " + std::to_string(r) + " takes slot " + std::to_string(row.slot) +
                             ", its sequence's next free slot is " + std::to_string(it->second));
        ++it->second;
        if (!row.embed) check_token(row.token, w_.config.vocab_size);
    }
    for (const int o : out_rows)
        if (o < 0 || o >= R) throw ModelError("forward: out row " + std::to_string(o) + " outside the rows");
    if (deepstack && deepstack->layers > 0 && !deepstack->rows.empty()) {
        if (deepstack->layers > w_.config.num_hidden_layers)
            throw ModelError("forward: " + std::to_string(deepstack->layers) + " deepstack levels for " +
                             std::to_string(w_.config.num_hidden_layers) + " decoder layers");
        if (!deepstack->data) throw ModelError("forward: deepstack rows without data");
        std::set<int> seen;
        for (const int r : deepstack->rows)
            if (r < 0 || r >= R || !seen.insert(r).second)
                throw ModelError("forward: deepstack row " + std::to_string(r) + " outside the rows or repeated");
    }
    return run(rows, out_rows, deepstack);
}

std::vector<float> Qwen3Cpu::run(std::span<const ForwardRow> rows, std::span<const int> out_rows,
                                 const DeepstackInput* deepstack) const {
    const Qwen3Config& c = w_.config;
    const int R = static_cast<int>(rows.size()), Hd = c.hidden_size, I = c.intermediate_size;
    const int NH = c.num_attention_heads, NKV = c.num_key_value_heads, D = c.head_dim;
    const int QD = NH * D, KD = NKV * D, group = NH / NKV;
    const auto sz = [](int a, int b) { return static_cast<std::size_t>(a) * static_cast<std::size_t>(b); };

    std::map<KVCache*, int> end;  // each cache's length after this step
    for (const auto& r : rows) end[r.cache] = std::max(end[r.cache], r.slot + 1);
    for (auto& [cache, n] : end) cache->reserve(n);

    std::vector<float> h(sz(R, Hd)), xn(sz(R, Hd)), q(sz(R, QD)), k(sz(R, KD)), v(sz(R, KD)), att(sz(R, QD)),
        tmp(sz(R, Hd)), gate(sz(R, I)), up(sz(R, I));
    for (int r = 0; r < R; ++r) {
        const ForwardRow& row = rows[static_cast<std::size_t>(r)];
        std::copy_n(row.embed ? row.embed : w_.embed.data() + sz(row.token, Hd), Hd, h.data() + sz(r, Hd));
    }
    const int ds_layers = deepstack && deepstack->data ? deepstack->layers : 0;
    const int ds_rows = deepstack ? static_cast<int>(deepstack->rows.size()) : 0;
    const float scale = 1.0f / std::sqrt(static_cast<float>(D));
    const auto bias = [](const std::vector<float>& b) { return b.empty() ? nullptr : b.data(); };

    for (int l = 0; l < c.num_hidden_layers; ++l) {
        const Qwen3LayerWeights& L = w_.layers[static_cast<std::size_t>(l)];
        cpu::rms_norm_to(h.data(), xn.data(), R, Hd, L.input_norm.data(), c.rms_norm_eps);
        cpu::linear(xn.data(), R, Hd, L.q_proj.data(), QD, bias(L.q_bias), q.data());
        cpu::linear(xn.data(), R, Hd, L.k_proj.data(), KD, bias(L.k_bias), k.data());
        cpu::linear(xn.data(), R, Hd, L.v_proj.data(), KD, bias(L.v_bias), v.data());
        tbb::parallel_for(0, R, [&](int r) {
            const ForwardRow& row = rows[static_cast<std::size_t>(r)];
            float* qr = q.data() + sz(r, QD);
            float* kr = k.data() + sz(r, KD);
            cpu::rms_norm(qr, NH, D, D, L.q_norm.data(), c.rms_norm_eps);  // per-head q/k norm
            cpu::rms_norm(kr, NKV, D, D, L.k_norm.data(), c.rms_norm_eps);
            if (mrope_) {
                cpu::mrope(qr, NH, D, row.pos, inv_freq_, mrope_section_);
                cpu::mrope(kr, NKV, D, row.pos, inv_freq_, mrope_section_);
            } else {
                cpu::rope(qr, NH, D, row.pos[0], inv_freq_);
                cpu::rope(kr, NKV, D, row.pos[0], inv_freq_);
            }
            std::copy_n(kr, KD, row.cache->k(l, row.slot));
            std::copy_n(v.data() + sz(r, KD), KD, row.cache->v(l, row.slot));
        });
        // Causal GQA attention: row r sees its own sequence's positions 0..pos.
        tbb::parallel_for(0, R * NH, [&](int task) {
            const int r = task / NH, hh = task % NH, kvh = hh / group;
            const ForwardRow& row = rows[static_cast<std::size_t>(r)];
            const float* qh = q.data() + sz(r, QD) + sz(hh, D);
            std::vector<float> s(static_cast<std::size_t>(row.slot + 1));
            float mx = -INFINITY;
            for (int p = 0; p <= row.slot; ++p) {
                const float* kp = row.cache->k(l, p) + sz(kvh, D);
                float dot = 0;
                for (int i = 0; i < D; ++i) dot += qh[i] * kp[i];
                s[static_cast<std::size_t>(p)] = dot * scale;
                mx = std::max(mx, dot * scale);
            }
            float sum = 0;
            for (auto& x : s) sum += (x = std::exp(x - mx));
            float* o = att.data() + sz(r, QD) + sz(hh, D);
            std::fill_n(o, D, 0.0f);
            for (int p = 0; p <= row.slot; ++p) {
                const float wgt = s[static_cast<std::size_t>(p)] / sum;
                const float* vp = row.cache->v(l, p) + sz(kvh, D);
                for (int i = 0; i < D; ++i) o[i] += wgt * vp[i];
            }
        });
        cpu::linear(att.data(), R, QD, L.o_proj.data(), Hd, bias(L.o_bias), tmp.data());
        for (std::size_t i = 0; i < h.size(); ++i) h[i] += tmp[i];
        cpu::rms_norm_to(h.data(), xn.data(), R, Hd, L.post_norm.data(), c.rms_norm_eps);
        cpu::linear(xn.data(), R, Hd, L.gate_proj.data(), I, nullptr, gate.data());
        cpu::linear(xn.data(), R, Hd, L.up_proj.data(), I, nullptr, up.data());
        cpu::swiglu(gate.data(), up.data(), gate.size());
        cpu::linear(gate.data(), R, I, L.down_proj.data(), Hd, nullptr, tmp.data());
        for (std::size_t i = 0; i < h.size(); ++i) h[i] += tmp[i];
        if (l < ds_layers)  // DeepStack: the vision features of level l join the image rows
            for (int i = 0; i < ds_rows; ++i) {
                const float* add = deepstack->data + (sz(l, ds_rows) + static_cast<std::size_t>(i)) * static_cast<std::size_t>(Hd);
                float* hr = h.data() + sz(deepstack->rows[static_cast<std::size_t>(i)], Hd);
                for (int e = 0; e < Hd; ++e) hr[e] += add[e];
            }
    }
    for (auto& [cache, n] : end) cache->set_length(std::max(cache->length(), n));

    const int O = static_cast<int>(out_rows.size());
    std::vector<float> sel(sz(O, Hd)), logits(sz(O, c.vocab_size));
    for (int i = 0; i < O; ++i) std::copy_n(h.data() + sz(out_rows[static_cast<std::size_t>(i)], Hd), Hd, sel.data() + sz(i, Hd));
    cpu::rms_norm(sel.data(), O, Hd, Hd, w_.final_norm.data(), c.rms_norm_eps);
    cpu::linear(sel.data(), O, Hd, w_.lm_head_data(), c.vocab_size, nullptr, logits.data());
    return logits;
}

}  // namespace cadmate::model
