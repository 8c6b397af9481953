#pragma once
// The Q-function's parameter vector theta (Eq. 6): a preallocated table of std::atomic<float>
// shared lock-free between the control thread (SARSA(lambda)) and the planning threads (DYNA).
//
// Every access is a relaxed load or store. add() is deliberately a load followed by a store,
// not a read-modify-write (fetch_add / CAS loop): when two threads add to the same weight at
// the same instant one of the two updates may be lost. Section IV-A of the paper accepts this:
// tile-coded features are sparse, so threads rarely touch the same weights, and a lost update is
// just a slightly smaller step of a stochastic approximation that is noisy anyway. An RMW would
// put a locked bus cycle (or a CAS retry loop) on every weight the control thread writes, which
// costs far more on the hot path than the rare lost update. The float never tears: every load
// sees some value that a thread really stored.
#include <atomic>
#include <cstddef>
#include <cstdint>

#include "rt/huge_pages.hpp"

namespace rtdyna::learner {

// Default table size 2^24 weights (64 MiB). Measured with `learn hashstats` (docs/RESULTS.md):
// the worst task, the two-link arm, writes ~470 000 distinct tiles in 10 000 s of SARSA(lambda);
// at 2^24 about 2 % of them share a weight with another tile (10 % at 2^22, 35 % at 2^20);
// the pendulum's ~14 000 tiles collide 0.07 % of the time.
inline constexpr int kDefaultTableBits = 24;

class WeightTable {
public:
    static_assert(std::atomic<float>::is_always_lock_free,
                  "the weight table must be lock-free: the control thread may never block");

    // True when size is a non-zero power of two (the hash is masked, not reduced modulo).
    static constexpr bool valid_size(std::size_t size) noexcept {
        return size != 0 && (size & (size - 1)) == 0;
    }

    // Setup code: allocates and zeroes size_pow2 weights, on 2 MiB pages where the kernel allows
    // (rt/huge_pages.hpp says why). Throws std::invalid_argument (message names the problem) when
    // size_pow2 is not a power of two, std::bad_alloc when the memory cannot be mapped.
    explicit WeightTable(std::size_t size_pow2);

    WeightTable(const WeightTable&) = delete;
    WeightTable& operator=(const WeightTable&) = delete;

    std::size_t size() const noexcept { return size_; }
    std::size_t mask() const noexcept { return size_ - 1; }

    // Any thread, real-time safe. i must be < size() (callers mask with mask()).
    float load(std::size_t i) const noexcept { return w_[i].load(std::memory_order_relaxed); }
    void store(std::size_t i, float v) noexcept { w_[i].store(v, std::memory_order_relaxed); }
    // Load + store, not an RMW: see the comment at the top of this file.
    void add(std::size_t i, float d) noexcept { store(i, load(i) + d); }

    // Setup / checkpoint code (not the real-time path; O(size)).
    void fill(float v) noexcept;
    // Every weight drawn uniformly from [lo, hi) by a generator seeded with seed (lo == hi: fill).
    void fill_uniform(float lo, float hi, std::uint64_t seed) noexcept;
    // Copy all size() weights out to / in from a plain float buffer of size() floats
    // (relaxed loads/stores: a snapshot taken while planners write is a valid, slightly
    // inconsistent parameter vector, which is all a checkpoint needs).
    void save(float* out) const noexcept;
    void load_all(const float* in) noexcept;
    // Direct access to the atomics, e.g. for writing a checkpoint without a copy.
    const std::atomic<float>* data() const noexcept { return w_; }
    std::atomic<float>* data() noexcept { return w_; }

private:
    std::size_t size_;
    rt::HugePageBuffer mem_;
    std::atomic<float>* w_;
};

}  // namespace rtdyna::learner
