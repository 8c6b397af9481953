#pragma once
// Hashed tile coding (Section III-B, Eq. 6; Section IV: g = 16 tilings of regularly displaced
// grids, after Sutton's tiles2). Each (s, a) activates exactly one tile in each of 16 grids;
// a tile is named by (tiling, tile coordinates, action) and hashed into the weight table.
//
// Displacement (tiles2 style): a tile is kTilings "quanta" wide; tiling t is shifted by
// t * (2d + 1) quanta (mod kTilings) in dimension d, so the grids are not all displaced along
// the diagonal. Widths are Table I's, in the physical units of each state dimension.
// Periodic (angle) dimensions: the number of tiles around the circle is rounded to an integer
// N = round(2*pi / width) (exact for every Table I width), the angle is measured from -pi, and
// tile coordinates are taken modulo N, so the grid wraps exactly at +-pi: an angle just below pi
// and one just above -pi fall into the same tiles.
//
// Immutable after construction: any number of threads may call features() at once.
#include <array>
#include <cstddef>
#include <cstdint>

#include "learner/problem.hpp"

namespace rtdyna::learner {

inline constexpr int kTilings = 16;

struct Features {
    std::array<uint32_t, kTilings> idx{};  // weight indices, one per tiling (may collide by hashing)
};

// Which instructions features_all() hashes with: the build's -march (portable), or, where the CPU
// has AVX-512 (DQ and VL), its 64-bit vector product, which x86-64-v3 lacks (best). The same
// features either way.
enum class TileIsa : uint8_t { best, portable };

class TileCoder {
public:
    // Setup code. Throws std::invalid_argument (message names the problem) when the problem has
    // no state dimensions or actions, a tile width <= 0 or not finite, or table_size is not a
    // power of two (or exceeds 2^32).
    TileCoder(const Problem& problem, std::size_t table_size, TileIsa isa = TileIsa::best);

    // Any thread, real-time safe. action in [0, action_count). Non-finite state values are
    // mapped to tile coordinate 0 rather than invoking undefined behaviour.
    void features(const StateVec& s, int action, Features& out) const noexcept;
    // All actions at once (tile coordinates are computed once, hashed per action).
    // out must have room for action_count() entries.
    void features_all(const StateVec& s, Features* out) const noexcept;

    // Diagnostics (hash-collision measurements): the 64-bit tile keys before they are masked to
    // the table size; two different tiles have equal keys with probability 2^-64.
    void keys(const StateVec& s, int action, std::array<uint64_t, kTilings>& out) const noexcept;

    // Whether features_all() runs its AVX-512 version (TileIsa::best on a CPU that has it).
    bool uses_avx512() const noexcept { return avx512_; }
    int state_dim() const noexcept { return dim_; }
    int action_count() const noexcept { return actions_; }
    std::size_t table_size() const noexcept { return mask_ + 1; }
    // Tiles around the circle in a periodic dimension (0 for a non-periodic one).
    int tiles_per_turn(int d) const noexcept { return wrap_tiles_[static_cast<std::size_t>(d)]; }

private:
    using Ints = std::array<int64_t, kMaxStateDim>;
    // State in quanta (1/kTilings of a tile); periodic dimensions measured from -pi, in [0, N*g).
    void quantise(const StateVec& s, Ints& q) const noexcept;
    // Tile coordinates of tiling t (periodic ones modulo N).
    void coords(const Ints& q, int tiling, Ints& c) const noexcept;
    // Hash of everything but the action, and the final mix with the action.
    uint64_t hash_coords(int tiling, const Ints& c) const noexcept;
    template <int Dim>
    void features_all_portable(const StateVec& s, Features* out) const noexcept;
    template <int Dim>
#if defined(__x86_64__)
    __attribute__((target("avx512f,avx512dq,avx512vl")))  // on the declaration, which callers see
#endif
    void features_all_avx512(const StateVec& s, Features* out) const noexcept;
    template <int Dim>
    void features_all_body(const StateVec& s, Features* out) const noexcept;
    using FeaturesAll = void (TileCoder::*)(const StateVec&, Features*) const noexcept;
    static uint64_t key(uint64_t h, int action) noexcept;
    uint32_t finish(uint64_t h, int action) const noexcept {
        return static_cast<uint32_t>(key(h, action) & mask_);
    }

    FeaturesAll features_all_ = nullptr;  // chosen by the constructor: dimension count and TileIsa
    bool avx512_ = false;
    int dim_ = 0;
    int actions_ = 0;
    uint64_t mask_ = 0;
    std::array<double, kMaxStateDim> quanta_per_unit_{};  // kTilings / width
    std::array<int, kMaxStateDim> wrap_tiles_{};          // N for periodic dims, else 0
};

}  // namespace rtdyna::learner
