#include "learner/tile_coding.hpp"

#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>

#include "learner/weight_table.hpp"

namespace rtdyna::learner {

namespace {

constexpr double kTwoPi = 6.283185307179586476925286766559;
constexpr double kPi = 3.141592653589793238462643383279;
// Quantised coordinates are clamped to this magnitude so that a huge (diverging) state
// converts to int64 without undefined behaviour; such states all share the edge tiles.
constexpr double kMaxQuanta = 1e15;

// splitmix64's finaliser: a bijective 64-bit mix with good avalanche.
constexpr uint64_t kMix1 = 0xBF58476D1CE4E5B9ull, kMix2 = 0x94D049BB133111EBull;
constexpr uint64_t mix64(uint64_t z) noexcept {
    z = (z ^ (z >> 30)) * kMix1;
    z = (z ^ (z >> 27)) * kMix2;
    return z ^ (z >> 31);
}
// key(): each action's odd multiple of this is added before the last mix.
constexpr uint64_t kActionStep = 0x9E3779B97F4A7C15ull;

// One odd multiplier per state dimension, and one for the tiling (hash_coords).
constexpr std::array<uint64_t, kMaxStateDim + 1> multipliers() noexcept {
    std::array<uint64_t, kMaxStateDim + 1> m{};
    for (std::size_t d = 0; d < m.size(); ++d) m[d] = mix64(0x6A09E667F3BCC909ull + d) | 1u;
    return m;
}
constexpr std::array<uint64_t, kMaxStateDim + 1> kMultiplier = multipliers();

// tiles2 displacement: tiling t is shifted by t (2d + 1) quanta (mod kTilings) in dimension d.
struct Offsets {
    int64_t v[kMaxStateDim][kTilings];
};
constexpr Offsets offsets() noexcept {
    Offsets o{};
    for (int d = 0; d < kMaxStateDim; ++d)
        for (int t = 0; t < kTilings; ++t) o.v[d][t] = (int64_t{t} * (2 * d + 1)) % kTilings;
    return o;
}
alignas(32) constexpr Offsets kOffsets = offsets();

constexpr int64_t pos_mod(int64_t a, int64_t b) noexcept {  // b > 0, result in [0, b)
    const int64_t r = a % b;
    return r < 0 ? r + b : r;
}

}  // namespace

TileCoder::TileCoder(const Problem& p, std::size_t table_size, TileIsa isa) {
    if (p.state_dim < 1 || p.state_dim > kMaxStateDim)
        throw std::invalid_argument("tile coding: state dimension " + std::to_string(p.state_dim) +
                                    " outside [1, " + std::to_string(kMaxStateDim) + "]");
    if (p.action_count < 1 || p.action_count > kMaxActions)
        throw std::invalid_argument("tile coding: action count " + std::to_string(p.action_count) +
                                    " outside [1, " + std::to_string(kMaxActions) + "]");
    if (!WeightTable::valid_size(table_size) || table_size > (std::size_t{1} << 32))
        throw std::invalid_argument("tile coding: table size " + std::to_string(table_size) +
                                    " is not a power of two <= 2^32");
    dim_ = p.state_dim;
    actions_ = p.action_count;
    mask_ = table_size - 1;
    for (int d = 0; d < dim_; ++d) {
        const auto k = static_cast<std::size_t>(d);
        double w = p.tile_width[k];
        if (!(w > 0.0) || !std::isfinite(w))
            throw std::invalid_argument("tile coding: tile width of dimension " +
                                        std::to_string(d) + " must be > 0");
        if (p.periodic[k]) {
            // An integer number of tiles around the circle, so that the grid wraps exactly.
            const double n = std::max(1.0, std::round(kTwoPi / w));
            wrap_tiles_[k] = static_cast<int>(n);
            w = kTwoPi / n;
        }
        quanta_per_unit_[k] = kTilings / w;
    }
#if defined(__x86_64__)  // elsewhere features_all_avx512 is the portable body, never chosen
    __builtin_cpu_init();
    avx512_ = isa == TileIsa::best && __builtin_cpu_supports("avx512dq") && __builtin_cpu_supports("avx512vl");
#else
    (void)isa;
#endif
    static_assert(kMaxStateDim == 6, "one entry per state dimension");
    static constexpr FeaturesAll kPortable[] = {
        &TileCoder::features_all_portable<1>, &TileCoder::features_all_portable<2>,
        &TileCoder::features_all_portable<3>, &TileCoder::features_all_portable<4>,
        &TileCoder::features_all_portable<5>, &TileCoder::features_all_portable<6>};
    static constexpr FeaturesAll kAvx512[] = {
        &TileCoder::features_all_avx512<1>, &TileCoder::features_all_avx512<2>,
        &TileCoder::features_all_avx512<3>, &TileCoder::features_all_avx512<4>,
        &TileCoder::features_all_avx512<5>, &TileCoder::features_all_avx512<6>};
    features_all_ = (avx512_ ? kAvx512 : kPortable)[dim_ - 1];
}

void TileCoder::quantise(const StateVec& s, Ints& q) const noexcept {
    for (int d = 0; d < dim_; ++d) {
        const auto k = static_cast<std::size_t>(d);
        double x = s[k];
        if (!std::isfinite(x)) x = 0.0;
        if (wrap_tiles_[k] > 0) {
            const int64_t period = int64_t{wrap_tiles_[k]} * kTilings;
            // Reduce to one turn first so that the product stays exact for any input angle.
            x = std::remainder(x, kTwoPi);  // [-pi, pi]
            const double v = std::floor((x + kPi) * quanta_per_unit_[k]);
            q[k] = pos_mod(static_cast<int64_t>(v), period);
        } else {
            double v = std::floor(x * quanta_per_unit_[k]);
            if (v > kMaxQuanta) v = kMaxQuanta;
            if (v < -kMaxQuanta) v = -kMaxQuanta;
            q[k] = static_cast<int64_t>(v);
        }
    }
}

void TileCoder::coords(const Ints& q, int tiling, Ints& c) const noexcept {
    static_assert(kTilings == 16, "the shift below divides by kTilings");
    for (int d = 0; d < dim_; ++d) {
        const auto k = static_cast<std::size_t>(d);
        const int64_t offset = kOffsets.v[k][tiling];
        // floor((q - offset) / 16): an arithmetic shift (defined for negatives since C++20).
        int64_t ci = (q[k] - offset) >> 4;
        // Periodic: q is in [0, 16 N) and offset in [0, 16), so ci is in [-1, N) and only -1
        // needs wrapping, without a 64-bit division.
        if (wrap_tiles_[k] > 0 && ci < 0) ci += wrap_tiles_[k];
        c[k] = ci;
    }
}

uint64_t TileCoder::hash_coords(int tiling, const Ints& c) const noexcept {
    // A multilinear hash, then one mix (one per tiling, where there was one per dimension). Two
    // different (tiling, coordinates) agree before the mix only if sum_d (c_d - c'_d) m_d = 0
    // mod 2^64. For odd m_d drawn at random that has probability 2^-(63 - j) when every
    // difference is a multiple of 2^j, so at most 2^-43 per pair of tiles for coordinate
    // differences below 2^20. These m_d are fixed constants from the same mix.
    uint64_t h = kMultiplier[kMaxStateDim] * static_cast<uint64_t>(tiling + 1);
    for (int d = 0; d < dim_; ++d)
        h += kMultiplier[static_cast<std::size_t>(d)] * static_cast<uint64_t>(c[static_cast<std::size_t>(d)]);
    return mix64(h);
}

uint64_t TileCoder::key(uint64_t h, int action) noexcept {
    // Each action hashed on its own. Adjacent weights per tile (h + action) read fewer cache
    // lines, but in a 10-run A/B on the cart-pole two runs of ten did not rise and two ended near
    // -6000, against none with this hash (docs/RESULTS.md, "The cheaper update in learning").
    return mix64(h + kActionStep * static_cast<uint64_t>(action + 1));
}

void TileCoder::keys(const StateVec& s, int action, std::array<uint64_t, kTilings>& out) const noexcept {
    Ints q{}, c{};
    quantise(s, q);
    for (int t = 0; t < kTilings; ++t) {
        coords(q, t, c);
        out[static_cast<std::size_t>(t)] = key(hash_coords(t, c), action);
    }
}

void TileCoder::features(const StateVec& s, int action, Features& out) const noexcept {
    Ints q{}, c{};
    quantise(s, q);
    for (int t = 0; t < kTilings; ++t) {
        coords(q, t, c);
        out.idx[static_cast<std::size_t>(t)] = finish(hash_coords(t, c), action);
    }
}

void TileCoder::features_all(const StateVec& s, Features* out) const noexcept {
    // Same features as features() for each action, with fewer instructions (callgrind, on the
    // cart-double-pole: 890 per call, against 3 400 a tiling at a time, a seventh of a planning
    // update's): tiling t's coordinate in dimension d, floor((q_d - o_td) / 16) with the
    // offset o_td in [0, 16), is floor(q_d / 16) when q_d mod 16 >= o_td and one less otherwise.
    // So each dimension's term of hash_coords's sum takes one of two values, both computed once,
    // and a tiling picks one per dimension; the sum is the same mod 2^64, so the keys are too.
    (this->*features_all_)(s, out);
}

namespace {
// Four tilings at a time in features_all below (GCC/Clang vector extensions; x86-64-v3 has no
// 64-bit vector product, and the compiler's from 32-bit ones still cost fewer instructions than
// the same selection made a tiling at a time: 2 330 per call).
typedef uint64_t U4 __attribute__((vector_size(4 * sizeof(uint64_t))));
typedef int64_t I4 __attribute__((vector_size(4 * sizeof(int64_t))));
typedef uint32_t W4 __attribute__((vector_size(4 * sizeof(uint32_t))));

// mix64 on each lane. Passed by reference: by value a vector's ABI depends on -march (-Wpsabi).
// Always inlined, so that the AVX-512 version's products are AVX-512's.
[[gnu::always_inline]] inline void mix64(const U4& in, U4& out) noexcept {
    U4 z = in;
    z = (z ^ (z >> 30)) * kMix1;
    z = (z ^ (z >> 27)) * kMix2;
    out = z ^ (z >> 31);
}

}  // namespace

template <int Dim>
void TileCoder::features_all_portable(const StateVec& s, Features* out) const noexcept {
    features_all_body<Dim>(s, out);
}

// The same body with AVX-512's 64-bit vector product (vpmullq) in mix64, where x86-64-v3 builds
// each 64-bit product of a lane from three 32-bit ones (the target attribute is on the
// declaration). Still four lanes, in 256-bit registers: the control thread runs it too, and
// 512-bit products slow some Intel cores' clock for a while after them (docs/RESULTS.md has the
// eight-lane version's time). Called only when the CPU has AVX-512 (the constructor asks).
template <int Dim>
void TileCoder::features_all_avx512(const StateVec& s, Features* out) const noexcept {
    features_all_body<Dim>(s, out);
}

template <int Dim>
[[gnu::always_inline]] inline void TileCoder::features_all_body(const StateVec& s, Features* out) const noexcept {
    static_assert(kTilings == 16, "the split below takes q mod kTilings");
    Ints q{};
    quantise(s, q);
    // m_d times the coordinate when q_d mod 16 >= o_td, and when not. Scalars, broadcast where
    // used: kept as vectors, the AVX-512 version built them lane by lane at four dimensions.
    uint64_t at[Dim], below[Dim];
    int64_t rest[Dim];
    for (int d = 0; d < Dim; ++d) {
        const auto k = static_cast<std::size_t>(d);
        const int64_t tile = q[k] >> 4;
        int64_t prev = tile - 1;
        if (wrap_tiles_[k] > 0 && prev < 0) prev += wrap_tiles_[k];  // as coords() wraps -1
        at[d] = kMultiplier[k] * static_cast<uint64_t>(tile);
        below[d] = kMultiplier[k] * static_cast<uint64_t>(prev);
        rest[d] = q[k] & 15;
    }
    const uint64_t mt = kMultiplier[kMaxStateDim];
    #pragma GCC unroll 4
    for (int g = 0; g < kTilings / 4; ++g) {
        const uint64_t t0 = 4 * static_cast<uint64_t>(g);
        U4 h = U4{t0 + 1, t0 + 2, t0 + 3, t0 + 4} * mt;
        #pragma GCC unroll 6
        for (int d = 0; d < Dim; ++d) {
            I4 offset;
            std::memcpy(&offset, &kOffsets.v[d][4 * g], sizeof offset);
            h += (I4{} + rest[d]) >= offset ? U4{} + at[d] : U4{} + below[d];
        }
        mix64(h, h);
        for (int a = 0; a < actions_; ++a) {
            U4 k;
            mix64(h + kActionStep * static_cast<uint64_t>(a + 1), k);  // key()
            const W4 idx = __builtin_convertvector(k & mask_, W4);
            std::memcpy(&out[a].idx[static_cast<std::size_t>(4 * g)], &idx, sizeof idx);
        }
    }
}

}  // namespace rtdyna::learner
