#pragma once
// The linear action-value function Q(s, a) = theta^T phi(s, a) (Eq. 6) over hashed tile coding,
// its gradient update (Eq. 8) and the epsilon-greedy policy derived from it (Eq. 2).
//
// A QFunction is a cheap view: a TileCoder (immutable) plus a reference to a WeightTable that
// other threads may write concurrently (DYNA's planners each build their own QFunction on the
// same table). The Problem must outlive it.
#include <cstddef>

#include "learner/problem.hpp"
#include "learner/tile_coding.hpp"
#include "learner/weight_table.hpp"
#include "rt/rng.hpp"

namespace rtdyna::learner {

class QFunction {
public:
    // Setup code; throws std::invalid_argument like TileCoder.
    QFunction(const Problem& problem, WeightTable& table);

    const Problem& problem() const noexcept { return *problem_; }
    const TileCoder& coder() const noexcept { return coder_; }
    WeightTable& table() noexcept { return *table_; }
    const WeightTable& table() const noexcept { return *table_; }
    int action_count() const noexcept { return coder_.action_count(); }

    // --- Any thread, real-time safe (noexcept, no allocation, no lock). ---
    double value(const Features& f) const noexcept;  // sum of the 16 active weights
    double value(const StateVec& s, int a) const noexcept;
    // Q(s, a) for every action: out[action_count()]; optionally the features too (f_out may be null).
    void values(const StateVec& s, double* out, Features* f_out = nullptr) const noexcept;

    // Eq. 8 with binary features: theta_i += step / kTilings for the 16 active weights, so that
    // Q(s, a) moves by `step` (= alpha * delta) when no two of them collide. The 1/g scaling is
    // the usual tile-coding convention (tiles2) under which Table I's alpha values are stable.
    void update(const Features& f, double step) noexcept;

    // Greedy action over q[action_count()], ties broken uniformly at random.
    int greedy(const double* q, rt::Rng& rng) const noexcept;
    // Eq. 2: with probability epsilon a uniformly random action (which may be the greedy one),
    // otherwise greedy; so the greedy action has probability 1 - eps + eps/|A|.
    int epsilon_greedy(const double* q, double epsilon, rt::Rng& rng) const noexcept;
    int epsilon_greedy(const StateVec& s, double epsilon, rt::Rng& rng) const noexcept;

private:
    const Problem* problem_;
    WeightTable* table_;
    TileCoder coder_;
};

// Setup code, before any thread reads the table: the problem's initial Q. Q(s,a) is the sum of
// kTilings weights, so each weight is (q_init + U[0, spread)) / kTilings and a fresh Q(s,a) is
// q_init plus the mean of kTilings uniform draws (grl's averaged weights start the same way).
void initialise_weights(WeightTable& table, const Problem& p, std::uint64_t seed) noexcept;

}  // namespace rtdyna::learner
