#pragma once
// The DYNA agent the experiment runner drives: SARSA(λ) on real steps (Algorithm 1, lines 3-12)
// plus a Dyna (model thread, planners). Real experience reaches the model through the SARSA
// agent's ExperienceSink; tick() is where lockstep waits for its K planning steps and
// single-threaded DYNA plans inline. Test trials (ε = 0, no learning) feed no data to the model
// and get no planning, so that only learning time buys model updates, unless
// DynaConfig::plan_in_test_trials lets the planners go on through them and
// DynaConfig::test_trial_data lets their experience in.
#include <chrono>
#include <cstdint>
#include <memory>

#include "learner/agent.hpp"
#include "learner/dyna.hpp"
#include "learner/sarsa_lambda.hpp"

namespace rtdyna::learner {

class DynaAgent final : public Agent, private ExperienceSink {
public:
    // Setup. q and its table must outlive the agent; k_per_step is the lockstep / inline budget.
    DynaAgent(QFunction& q, const SarsaConfig& sarsa, const DynaConfig& dyna, uint64_t k_per_step,
              const Environment* env = nullptr);

    const char* name() const noexcept override { return "dyna"; }
    void start() override;
    void stop() noexcept override;

    // --- Control thread, real-time safe (free timing; lockstep/inline wait or plan in tick). ---
    int begin_episode(const StateVec& s0, bool test_trial, rt::Rng& rng) noexcept override;
    int step(double r, const StateVec& s_next, bool terminal, rt::Rng& rng) noexcept override;
    int choose(double r, const StateVec& s_next, bool terminal, rt::Rng& rng) noexcept override;
    void learn() noexcept override { sarsa_.learn(); }
    void end_episode(bool timeout) noexcept override;
    void tick(const TickInfo& info) noexcept override;
    AgentStats stats() const noexcept override;

    Dyna& dyna() noexcept { return dyna_; }
    uint64_t k_per_step() const noexcept { return k_; }
    // Whether the planners run during a step of this kind of trial (any thread: reads the config).
    bool plans_in(bool test_trial) const noexcept { return !test_trial || dyna_.config().plan_in_test_trials; }

private:
    void on_start_state(const StateVec& s0, bool test_trial) noexcept override;
    void on_transition(const Transition& t, bool test_trial) noexcept override;

    SarsaLambda sarsa_;
    Dyna dyna_;
    uint64_t k_;
    uint64_t learning_ticks_ = 0;  // control steps of learning trials (agent thread only)
    uint64_t planned_ticks_ = 0;   // control steps with the planners on (agent thread only)
    std::chrono::steady_clock::time_point t0_{};
    double wall_s_ = 0;
};

}  // namespace rtdyna::learner
