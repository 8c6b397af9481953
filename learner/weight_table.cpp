#include "learner/weight_table.hpp"

#include <new>
#include <stdexcept>
#include <string>

#include "rt/rng.hpp"

namespace rtdyna::learner {

namespace {
std::size_t checked_size(std::size_t size) {
    if (!WeightTable::valid_size(size))
        throw std::invalid_argument("weight table size " + std::to_string(size) +
                                    " is not a power of two");
    return size;
}
}  // namespace

WeightTable::WeightTable(std::size_t size_pow2)
    : size_(checked_size(size_pow2)),
      mem_(size_ * sizeof(std::atomic<float>)),
      w_(static_cast<std::atomic<float>*>(mem_.data())) {
    // Begin each weight's lifetime (and fault the pages in, 2 MiB at a time where advised).
    for (std::size_t i = 0; i < size_; ++i) new (&w_[i]) std::atomic<float>(0.0f);
}

void WeightTable::fill(float v) noexcept {
    for (std::size_t i = 0; i < size_; ++i) w_[i].store(v, std::memory_order_relaxed);
}

void WeightTable::fill_uniform(float lo, float hi, std::uint64_t seed) noexcept {
    if (!(hi > lo)) {
        fill(lo);
        return;
    }
    rt::Rng rng(seed);
    for (std::size_t i = 0; i < size_; ++i)
        w_[i].store(static_cast<float>(rng.uniform(lo, hi)), std::memory_order_relaxed);
}

void WeightTable::save(float* out) const noexcept {
    for (std::size_t i = 0; i < size_; ++i) out[i] = w_[i].load(std::memory_order_relaxed);
}

void WeightTable::load_all(const float* in) noexcept {
    for (std::size_t i = 0; i < size_; ++i) w_[i].store(in[i], std::memory_order_relaxed);
}

}  // namespace rtdyna::learner
