#pragma once
// One DYNA planning loop (Algorithm 1, lines 19-27): trajectory sampling on a model with SARSA(0)
// updates into the shared weight table. Owned by exactly one thread (a planning thread, or the
// agent thread in single-threaded DYNA); its counters may be read from any thread.
#include <atomic>
#include <cstdint>
#include <memory>

#include "learner/dyna_options.hpp"
#include "learner/model.hpp"
#include "learner/problem.hpp"
#include "learner/q_function.hpp"
#include "rt/rng.hpp"
#include "rt/seqlock.hpp"

namespace rtdyna::learner {

class Dyna;
struct DynaConfig;

// Single-writer counters, read by others: relaxed atomics on their own cache line (no racy plain
// counters, no locked RMW on the hot path: the owner does load + store).
struct alignas(64) PlannerCounters {
    std::atomic<uint64_t> steps{0}, updates{0}, episodes{0}, terminals{0}, unreliable{0}, failed{0}, timeouts{0},
        out_of_range{0};
    static void bump(std::atomic<uint64_t>& c) noexcept {
        c.store(c.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
    }
};

class Planner {
public:
    // Setup. env is needed for cfg.known_reward and PlanStart::task_start; owner (may be null)
    // supplies the current state.
    Planner(const Problem& p, WeightTable& table, Model& model, const DynaConfig& cfg, const Environment* env,
            const Dyna* owner, uint64_t seed);

    // The owning thread. One planning step: a prediction and, if it is usable, one SARSA(0)
    // update. Returns true if an update was made. noexcept, allocation-free, lock-free.
    bool step() noexcept;
    // Why the last step made no update (for tests and diagnostics).
    PredictStatus last_status() const noexcept { return last_status_; }
    // How it reads the model out: the configured readout, less the draws it replaces: the
    // reward's and termination's with the known reward, the reward's with the mean reward.
    Readout readout() const noexcept { return readout_; }
    bool in_episode() const noexcept { return in_episode_; }
    void end_episode() noexcept { in_episode_ = false; }

    const PlannerCounters& counters() const noexcept { return c_; }
    rt::Rng& rng() noexcept { return rng_; }
    // Any thread: the generator's state at the start of the planner's current episode (a
    // checkpoint taken while the planner runs resumes from there: the episode in flight is
    // replanned, the stream stays this planner's own).
    rt::Rng::State rng_snapshot() const noexcept { return rng_snapshot_.load(); }
    // Setup only (the planner's thread not running): continue from a saved state.
    void set_rng_state(const rt::Rng::State& st) noexcept {
        rng_.set_state(st);
        rng_snapshot_.store(st);
    }

private:
    bool begin() noexcept;

    const Problem& p_;
    QFunction q_;
    std::unique_ptr<ModelReader> reader_;
    const Environment* env_;
    const Dyna* owner_;
    Readout readout_;
    PlanStart start_;
    bool known_reward_;
    bool mean_reward_;
    double reward_sd_bonus_;
    double reward_scale_, reward_offset_;
    double alpha_, epsilon_, gamma_;
    int episode_cap_;
    OutOfRange out_of_range_;
    rt::Rng rng_;
    rt::Seqlock<rt::Rng::State> rng_snapshot_;
    bool in_episode_ = false;
    int ep_steps_ = 0;
    StateVec s_{};
    int a_ = 0;
    Features f_{};
    PredictStatus last_status_ = PredictStatus::ok;
    PlannerCounters c_;
};

}  // namespace rtdyna::learner
