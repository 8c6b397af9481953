#pragma once
// What a planner needs of a model of the plant (Section III-C): one-step predictions of
// (s, a) -> (s', r, terminal) with an uncertainty, and experienced states to start from.
// LwrModel (Section III-D) and PerfectModel (the true plant, Figure 6's dashed lines) implement
// it; SOGP (Section III-E) can too.
//
// Threads: a Model is written by exactly one thread (the model thread, or the agent thread for
// single-threaded DYNA) through add/add_start_state/publish, and read by planners, each through
// its own ModelReader. Readers never block and never see a half-built model.
#include <cstddef>
#include <cstdint>
#include <memory>

#include "learner/problem.hpp"
#include "rt/rng.hpp"

namespace rtdyna::learner {

// Stochastic: draw s' and r from the predicted normal distribution, termination from a Bernoulli
// of its predicted mean (Section III-D). Mean: the deterministic readout (Table II): s' and r at
// their means, termination when its mean is >= 0.5. MeanDrawnTermination: s' and r at their
// means, termination still drawn from its Bernoulli: the other reading of Section VI-C's "taking
// only the mean", since Section III-D draws termination from its mean alone in either case.
// MeanState: the stochastic readout but for s' at its mean, a diagnostic of what the draw of the
// next state does for the planning. MeanReward, its counterpart: the stochastic readout but for r
// at its mean, what a planner with DynaConfig::mean_reward reads (without_reward_draw below).
// DrawnState: s' drawn, r and termination at their means (as Mean reads them): what a planner
// with the known reward reads, since the task's reward and termination replace the model's
// (without_reward_and_termination_draws below). A planner that replaces a drawn value reads it
// undrawn, since drawing it would only spend random numbers.
enum class Readout : uint8_t { stochastic, mean, mean_drawn_termination, mean_state, drawn_state, mean_reward };
// What a readout draws: every model reads its fit out through these three.
constexpr bool draws_state(Readout r) noexcept {
    return r == Readout::stochastic || r == Readout::drawn_state || r == Readout::mean_reward;
}
constexpr bool draws_reward(Readout r) noexcept { return r == Readout::stochastic || r == Readout::mean_state; }
constexpr bool draws_termination(Readout r) noexcept { return r != Readout::mean && r != Readout::drawn_state; }
// The readout r without its reward's draw: the same next state and termination.
constexpr Readout without_reward_draw(Readout r) noexcept {
    if (r == Readout::stochastic) return Readout::mean_reward;
    if (r == Readout::mean_state) return Readout::mean_drawn_termination;
    return r;
}
// The readout r without its reward's and termination's draws: the same next state.
constexpr Readout without_reward_and_termination_draws(Readout r) noexcept {
    return draws_state(r) ? Readout::drawn_state : Readout::mean;
}

// Why a prediction failed (never a NaN in the output): named results for the planner.
enum class PredictStatus : uint8_t {
    ok,
    no_model,            // nothing published yet
    too_few_neighbours,  // fewer stored transitions than k = 4 (dim S + dim A) (Eq. 10)
    singular_system,     // the regularised normal equations (Eq. 16) failed to factorise
    no_residual_dof,     // n_LWR <= p_LWR: the variance of Eq. 19 is undefined
    bad_input,           // non-finite state or action index out of range
    non_finite,          // the fit produced a non-finite mean or variance
};
const char* to_string(PredictStatus s) noexcept;

struct Prediction {
    StateVec s_next{};  // angles wrapped to [-π, π)
    double r = 0.0;
    double r_mean = 0.0;  // the reward's predicted mean: r before the stochastic readout's draw
    bool terminal = false;
    StateVec s_sd{};          // predicted standard deviation of each state dimension (Eq. 19)
    double r_sd = 0.0;
    double terminal_p = 0.0;  // predicted mean of the termination flag (linear probability)
};

class ModelReader {
public:
    virtual ~ModelReader() = default;
    // The planning thread that owns this reader. Allocation-free, lock-free, never blocks.
    // Switch to the newest published model (cheap; a planner calls it once per step).
    virtual void refresh() noexcept = 0;
    // Transitions in the model this reader sees (0: no model yet).
    virtual std::size_t size() const noexcept = 0;
    virtual PredictStatus predict(const StateVec& s, int a, Readout readout, rt::Rng& rng,
                                  Prediction& out) noexcept = 0;
    // An experienced start state / any experienced state of the visible model; false if none.
    virtual bool random_start_state(rt::Rng& rng, StateVec& s) const noexcept = 0;
    virtual bool random_state(rt::Rng& rng, StateVec& s) const noexcept = 0;
};

class Model {
public:
    virtual ~Model() = default;
    // Setup: one reader per planning thread (a bounded number; nullptr when exhausted).
    virtual std::unique_ptr<ModelReader> make_reader() = 0;
    // Writer thread only (model thread, or the agent in single-threaded DYNA). Allocation-free.
    virtual void add(const Transition& t) noexcept = 0;
    virtual void add_start_state(const StateVec& s) noexcept = 0;
    // Writer thread only: make everything added so far visible to readers (LWR: build a kd-tree
    // off to the side, publish it, free trees no reader holds). May allocate. Not real-time.
    virtual void publish() = 0;
    virtual std::size_t size() const noexcept = 0;            // transitions added
    virtual std::size_t start_count() const noexcept = 0;     // start states added
    virtual std::size_t published_size() const noexcept = 0;  // transitions readers see
    virtual std::uint64_t rebuilds() const noexcept = 0;
    virtual std::uint64_t dropped() const noexcept = 0;       // store full
    virtual int neighbours() const noexcept = 0;              // k (0 if not a kNN model)
};

}  // namespace rtdyna::learner
