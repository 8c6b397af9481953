#pragma once
// The interface every learning agent implements (SARSA(lambda), DYNA, LLFQI), driven by the
// accelerated experiment runner (learner/experiment.hpp) and by the real-time controller.
//
// Call sequence per episode, all from one thread (the control thread):
//   a = begin_episode(s0, test_trial, rng); tick(...)
//   repeat: a = step(r, s_next, terminal, rng); tick(...)     (until terminal or time-out)
//   end_episode(timeout)
// start() once before the first episode and stop() once after the last (e.g. DYNA starts and
// joins its planning threads there). test_trial: epsilon = 0 and no learning (Section VI).
//
// Experienced data for a model: an agent that learns from real steps reports every start state
// and transition (s, a, r, s', terminal) to its ExperienceSink, if one is set (SarsaLambda does).
// A DYNA agent wraps a SarsaLambda, sets itself (or its model feeder) as the sink, and plans
// in tick() or on its own threads.
#include <array>
#include <cstdint>
#include <cstring>

#include "learner/problem.hpp"
#include "rt/rng.hpp"

namespace rtdyna::learner {

// Receives real experience. Called on the control thread: implementations must be real-time
// safe (e.g. push into a preallocated SPSC ring), noexcept, no allocation.
class ExperienceSink {
public:
    virtual ~ExperienceSink() = default;
    virtual void on_start_state(const StateVec& s0, bool test_trial) noexcept = 0;
    // A time-out is not terminal: t.terminal is true only for an absorbing state.
    virtual void on_transition(const Transition& t, bool test_trial) noexcept = 0;
};

struct AgentStats {
    uint64_t episodes = 0;
    uint64_t control_steps = 0;   // real (or simulated-real) steps taken
    uint64_t td_updates = 0;      // SARSA updates on real steps
    uint64_t planning_updates = 0;
    uint64_t trace_evictions = 0;
    uint64_t max_traces = 0;      // largest trace list seen
    // Algorithm-specific figures (e.g. "updates_per_s", "k_per_step"): the runner averages each
    // over runs and writes it into the JSON table under its name. name must be a string literal.
    struct Extra {
        const char* name = nullptr;
        double value = 0.0;
    };
    static constexpr int kMaxExtra = 16;  // enough for every agent's (DYNA's runner adds 12)
    std::array<Extra, kMaxExtra> extra{};
    int extra_count = 0;
    void add_extra(const char* name, double value) noexcept {
        if (extra_count < kMaxExtra) extra[static_cast<std::size_t>(extra_count++)] = {name, value};
    }
    // The figure added under name, or nullptr.
    const Extra* find_extra(const char* name) const noexcept {
        for (int i = 0; i < extra_count; ++i)
            if (std::strcmp(extra[static_cast<std::size_t>(i)].name, name) == 0) return &extra[static_cast<std::size_t>(i)];
        return nullptr;
    }
};

// What the runner knows at each control step.
struct TickInfo {
    double sim_time_s = 0.0;      // simulated learning time so far (test trials not counted)
    uint64_t learning_steps = 0;  // control steps of learning trials so far (sim_time_s = this * dt)
    uint64_t control_step = 0;    // control steps so far in this run (learning and test)
    bool test_trial = false;
};

class Agent {
public:
    virtual ~Agent() = default;
    virtual const char* name() const noexcept = 0;

    // Setup: before the first / after the last episode (not real-time).
    virtual void start() {}
    virtual void stop() noexcept {}

    // --- Control thread, real-time safe: noexcept, no allocation, no lock. ---
    // Starts an episode in s0 and returns the first action index.
    virtual int begin_episode(const StateVec& s0, bool test_trial, rt::Rng& rng) noexcept = 0;
    // Reward r and next state for the action last returned; returns the next action index
    // (ignored by the caller when terminal). Learns unless in a test trial.
    virtual int step(double r, const StateVec& s_next, bool terminal, rt::Rng& rng) noexcept = 0;
    // step() in two halves, for a controller that sends the command as soon as it is known:
    // choose() records the transition and picks the next action from the current Q (as step()
    // does, before its update), learn() then makes the update; choose() + learn() is exactly
    // step(). An agent that cannot split does all of it in choose(). begin_episode() and
    // end_episode() finish a pending learn() first.
    virtual int choose(double r, const StateVec& s_next, bool terminal, rt::Rng& rng) noexcept {
        return step(r, s_next, terminal, rng);
    }
    virtual void learn() noexcept {}
    // After the last step of an episode. timeout: the episode was cut by the trial length
    // (the last step already bootstrapped, as a time-out is not a terminal state).
    virtual void end_episode(bool timeout) noexcept = 0;
    // Once per control step, after the agent chose an action and before it is applied: the
    // control period. DYNA waits here for its planners (--lockstep) or plans inline.
    virtual void tick(const TickInfo&) noexcept {}

    // Any time from the owning thread (may be approximate while planners run).
    virtual AgentStats stats() const noexcept = 0;
};

}  // namespace rtdyna::learner
