#pragma once
// The accelerated experiment of Section VI: alternate one learning trial and one test trial
// (epsilon = 0, no learning), record each test trial's cumulative (undiscounted) reward against
// the simulated learning time used so far, until a simulated-time budget is spent.
//
// Simulated time counts learning trials only (control steps taken * control step); test trials
// are measurements. A trial ends at a terminal state (absorbing) or after Problem::trial_s (a
// time-out). Runs are deterministic for a seed when the agent is (SARSA(lambda) is): the
// environment's start states and the agent draw from two generators derived from the seed.
#include <cstdint>
#include <functional>
#include <vector>

#include "learner/agent.hpp"
#include "learner/problem.hpp"
#include "rt/rng.hpp"

namespace rtdyna::learner {

struct CurvePoint {
    double sim_time_s = 0.0;   // learning time used before this test trial
    double test_return = 0.0;  // cumulative reward of the test trial
};

struct ExperimentConfig {
    double max_time_s = 1000.0;  // simulated learning time budget
    uint64_t seed = 1;           // run seed (callers derive one per run, see run_seed())
    // Stop early once the rise threshold was passed and this many further test trials ran
    // (negative: never stop early). Keeps the end performance's last 10 trials after the rise.
    int stop_after_rise_trials = -1;
    double rise_threshold = 0.0;
};

struct RunResult {
    std::vector<CurvePoint> curve;
    double sim_time_s = 0.0;
    uint64_t learning_trials = 0;
    double wall_s = 0.0;
    AgentStats stats{};
};

// One seed per run, independent of how runs are spread over threads.
uint64_t run_seed(uint64_t base_seed, int run_index) noexcept;

// The start states of a run's trials, in the order run_experiment draws them: learning trial 1,
// test trial 1, learning trial 2, ... from the environment's own generator, seeded with the run
// seed. Nothing else draws from that generator, so `learn starts` can list a run's start states
// without running it.
class TrialStarts {
public:
    TrialStarts(const Environment& env, uint64_t seed) noexcept : env_(&env), rng_(seed) {}
    StateVec next() noexcept { return env_->start(rng_); }

private:
    const Environment* env_;
    rt::Rng rng_;
};

// Number of control steps in one trial: round(trial_s / control_step_s), at least 1.
int steps_per_trial(const Problem& p) noexcept;

// Runs one episode from s0 (learning or test) and returns its cumulative reward; steps_out
// receives the number of control steps taken. Calls agent.begin_episode/step/tick/end_episode.
double run_episode(const Problem& p, const Environment& env, Agent& agent, const StateVec& s0,
                   bool test_trial, rt::Rng& agent_rng, TickInfo& tick, int* steps_out = nullptr);

// The whole run: agent.start(), trials until max_time_s, agent.stop(). on_test (may be empty)
// is called after each test trial (progress reporting).
RunResult run_experiment(const Problem& p, const Environment& env, Agent& agent,
                         const ExperimentConfig& cfg,
                         const std::function<void(const CurvePoint&)>& on_test = {});

}  // namespace rtdyna::learner
