#pragma once
// A small, fast, seedable PRNG (xoshiro256**, public domain algorithm by Blackman and Vigna),
// so that every thread owns its own generator and a seed reproduces a run exactly.
// Never shared between threads; no allocation; safe on the real-time path.
#include <cstdint>
#include <cmath>

#include "rt/ziggurat.hpp"

namespace rtdyna::rt {

class Rng {
public:
    explicit Rng(uint64_t seed = 1) noexcept { reseed(seed); }

    void reseed(uint64_t seed) noexcept {
        // splitmix64 spreads a small seed over the whole state.
        for (auto& w : s_) {
            seed += 0x9E3779B97F4A7C15ull;
            uint64_t z = seed;
            z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
            z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
            w = z ^ (z >> 31);
        }
    }

    uint64_t next() noexcept {
        const uint64_t result = rotl(s_[1] * 5, 7) * 9;
        const uint64_t t = s_[1] << 17;
        s_[2] ^= s_[0]; s_[3] ^= s_[1]; s_[1] ^= s_[2]; s_[0] ^= s_[3];
        s_[2] ^= t;
        s_[3] = rotl(s_[3], 45);
        return result;
    }

    // Uniform in [0, 1).
    double uniform() noexcept { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
    double uniform(double lo, double hi) noexcept { return lo + (hi - lo) * uniform(); }
    // Uniform integer in [0, n), n > 0 (Lemire's multiply-shift; bias < 2^-32 for small n).
    uint32_t below(uint32_t n) noexcept {
        return static_cast<uint32_t>((static_cast<uint64_t>(static_cast<uint32_t>(next() >> 32)) * n) >> 32);
    }
    // Standard normal by the ziggurat method (rt/ziggurat.hpp): the low 8 bits of one draw pick
    // the layer, bit 8 the sign and the top 53 bits the point in the layer's box, which is under
    // the curve in about 99 % of draws. No cached value: the state stays a plain copyable struct.
    double normal() noexcept {
        const auto& t = ziggurat::kTable;
        for (;;) {
            const uint64_t b = next();
            const int i = static_cast<int>(b & 0xFF);
            const double x = static_cast<double>(b >> 11) * 0x1.0p-53 * t.x[i];
            const bool negative = (b >> 8) & 1;
            if (x < t.x[i + 1]) return negative ? -x : x;
            if (i == 0) {  // the tail beyond r (Marsaglia's method for a normal tail)
                const double r = ziggurat::kTailStart;
                double a, y;
                do {
                    a = -std::log(1.0 - uniform()) / r;
                    y = -std::log(1.0 - uniform());
                } while (y + y < a * a);
                return negative ? -(r + a) : r + a;
            }
            // The wedge between the box's inner edge and the curve.
            if (t.f[i] + uniform() * (t.f[i + 1] - t.f[i]) < std::exp(-0.5 * x * x)) return negative ? -x : x;
        }
    }

    // The whole state, for checkpoints.
    struct State { uint64_t s[4]; };
    State state() const noexcept { return {{s_[0], s_[1], s_[2], s_[3]}}; }
    void set_state(const State& st) noexcept { for (int i = 0; i < 4; ++i) s_[i] = st.s[i]; }

private:
    static uint64_t rotl(uint64_t x, int k) noexcept { return (x << k) | (x >> (64 - k)); }
    uint64_t s_[4];
};

}  // namespace rtdyna::rt
