#pragma once
// The LWR model's memory: every experienced transition, preallocated at start (Section III-D).
//
// Each row keeps s, a, Δs = s' − s (angles wrapped), r and the termination flag t, plus the
// normalised model input q = [s, a] (Eq. 9) in float, which is what the kd-tree indexes.
//
// Concurrency: one writer (the model thread) appends; any number of readers (planners) read rows
// [0, n) where n was published to them with release/acquire (LwrModel publishes n together with a
// kd-tree). Rows are never modified after append and the arrays never move, so a reader of a row
// below its published n never races with the writer. The store never overwrites: when full, new
// transitions are dropped and counted (100 000 rows = 50 min of pendulum experience).
#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "learner/problem.hpp"

namespace rtdyna::learner {

inline constexpr int kMaxModelInputDim = kMaxStateDim + kMaxActionDim;  // 8
inline constexpr int kMaxModelOutputDim = kMaxStateDim + 2;            // Δs, r, t

// How model inputs are normalised: every dimension to its range (Eq. 9), angle dimensions wrapped
// first, so that a periodic dimension has period 2π/(hi − lo) in scaled units.
struct ModelSpace {
    int state_dim = 0;
    int action_dim = 0;
    int input_dim() const noexcept { return state_dim + action_dim; }
    int output_dim() const noexcept { return state_dim + 2; }
    std::array<double, kMaxModelInputDim> lo{}, inv_range{};
    std::array<float, kMaxModelInputDim> period{};  // scaled units; 0 = not periodic
    std::array<bool, kMaxStateDim> periodic{};
    StateVec state_range{};                          // hi − lo, for the "unreliable" test
    std::array<ActionVec, kMaxActions> actions{};
    int action_count = 0;

    static ModelSpace from(const Problem& p) noexcept;
    // q = [s, a] normalised (Eq. 9). Thread-safe, allocation-free.
    void input(const StateVec& s, int a, float* q) const noexcept;
};

// Wrap an angle into [-π, π).
double wrap_angle(double x) noexcept;

enum class StoreError : uint8_t { ok, full, bad_action, non_finite, bad_file, dimension_mismatch };
const char* to_string(StoreError e) noexcept;

class TransitionStore {
public:
    TransitionStore(const ModelSpace& space, std::size_t capacity = 100000);

    // Model thread only. Allocation-free. Returns ok or why the row was dropped.
    StoreError append(const Transition& t) noexcept;
    // Model thread only: remember a start state of an experienced episode (Table II default).
    StoreError add_start_state(const StateVec& s) noexcept;

    // Rows written so far (writer's view; readers must use the n published with a tree).
    std::size_t size() const noexcept { return size_.load(std::memory_order_acquire); }
    std::size_t capacity() const noexcept { return capacity_; }
    std::size_t start_count() const noexcept { return starts_size_.load(std::memory_order_acquire); }
    std::uint64_t dropped() const noexcept { return dropped_.load(std::memory_order_relaxed); }
    const ModelSpace& space() const noexcept { return space_; }

    // Readers (any thread), for rows below a published count.
    const float* input(std::size_t i) const noexcept { return &inputs_[i * kStride]; }
    const double* output(std::size_t i) const noexcept { return &outputs_[i * kOutStride]; }
    const Transition& raw(std::size_t i) const noexcept { return raw_[i]; }
    const StateVec& start_state(std::size_t i) const noexcept { return starts_[i]; }
    // A uniform draw among the first `rows` rows / `starts` start states that a reader sees (the
    // counts published with its model). No start state yet: any row. False if there is no row.
    bool draw_state(rt::Rng& rng, std::size_t rows, StateVec& s) const noexcept {
        if (rows == 0) return false;
        s = raw_[rng.below(static_cast<std::uint32_t>(rows))].s;
        return true;
    }
    bool draw_start_state(rt::Rng& rng, std::size_t starts, std::size_t rows, StateVec& s) const noexcept {
        if (starts == 0) return draw_state(rng, rows, s);
        s = starts_[rng.below(static_cast<std::uint32_t>(starts))];
        return true;
    }

    static constexpr int kStride = kMaxModelInputDim;      // floats per input row
    static constexpr int kOutStride = kMaxModelOutputDim;  // doubles per output row

    // Checkpoint hook: raw transitions and start states, binary, this machine's byte order.
    // Not for concurrent use with append (call while the model thread is stopped).
    StoreError save(const std::string& path) const;
    StoreError load(const std::string& path);  // appends to the current content

private:
    ModelSpace space_;
    std::size_t capacity_;
    std::vector<float> inputs_;
    std::vector<double> outputs_;
    std::vector<Transition> raw_;
    std::vector<StateVec> starts_;
    std::atomic<std::size_t> size_{0};
    std::atomic<std::size_t> starts_size_{0};
    std::atomic<std::uint64_t> dropped_{0};
};

}  // namespace rtdyna::learner
