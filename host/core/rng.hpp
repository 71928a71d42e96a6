// Portable random numbers: xoshiro256** (Blackman & Vigna) seeded through splitmix64,
// doubles from the top 53 bits, integers by rejection (no modulo bias), normals by
// Box-Muller. std::*_distribution are implementation-defined (libstdc++ and libc++ give
// different numbers for the same engine), so every draw here is spelled out, and the same
// seed gives the same numbers on every platform. Used by `cadmate synth` (docs/synth.md
// for its stream derivation), the embedded default rollouts and the randomized tests.
#pragma once

#include <cmath>
#include <cstdint>
#include <utility>
#include <vector>

namespace cadmate {


// splitmix64 finaliser (Stafford variant 13), a bijection on 64-bit words.
inline uint64_t mix64(uint64_t z) {
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

class Rng {
public:
    explicit Rng(uint64_t key) {
        uint64_t sm = key;
        for (auto& w : s_) {
            sm += 0x9E3779B97F4A7C15ull;
            w = mix64(sm);
        }
    }
    // The stream for (seed, index, stream): see the header comment.
    static Rng stream(uint64_t seed, uint64_t index, uint64_t stream) {
        return Rng(mix64(mix64(mix64(seed) ^ index) ^ stream));
    }

    uint64_t next() {
        const uint64_t result = rotl(s_[1] * 5, 7) * 9;
        const uint64_t t = s_[1] << 17;
        s_[2] ^= s_[0];
        s_[3] ^= s_[1];
        s_[1] ^= s_[2];
        s_[0] ^= s_[3];
        s_[2] ^= t;
        s_[3] = rotl(s_[3], 45);
        return result;
    }
    // [0, 1) with 53 random bits.
    double unit() { return double(next() >> 11) * 0x1.0p-53; }
    double uniform() { return unit(); }
    // [a, b)
    double uniform(double a, double b) { return a + (b - a) * unit(); }
    // Integer in [lo, hi] inclusive, unbiased (rejection on the top of the range).
    int integer(int lo, int hi) {
        if (hi <= lo) return lo;
        const uint64_t range = uint64_t(int64_t(hi) - int64_t(lo)) + 1;
        const uint64_t limit = UINT64_MAX - (UINT64_MAX % range);
        uint64_t x;
        do x = next();
        while (x >= limit);
        return int(int64_t(lo) + int64_t(x % range));
    }
    bool chance(double p) { return unit() < p; }
    // Standard normal (Box-Muller, one value per call, no cached state).
    double normal() {
        const double u1 = 1.0 - unit();  // (0, 1]
        const double u2 = unit();
        return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
    }
    template <class T>
    const T& pick(const std::vector<T>& v) { return v[size_t(integer(0, int(v.size()) - 1))]; }
    // Fisher-Yates with our own integer draw.
    template <class T>
    void shuffle(std::vector<T>& v) {
        for (int i = int(v.size()) - 1; i > 0; --i) std::swap(v[size_t(i)], v[size_t(integer(0, i))]);
    }

private:
    static uint64_t rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
    uint64_t s_[4];
};

}  // namespace cadmate
