#include "learner/dyna_agent.hpp"

namespace rtdyna::learner {

DynaAgent::DynaAgent(QFunction& q, const SarsaConfig& sarsa, const DynaConfig& dyna, uint64_t k_per_step,
                     const Environment* env)
    : sarsa_(q, sarsa), dyna_(q.problem(), q.table(), dyna, env), k_(k_per_step) {
    sarsa_.set_experience_sink(this);
}

void DynaAgent::start() {
    t0_ = std::chrono::steady_clock::now();
    dyna_.start();
}

void DynaAgent::stop() noexcept {
    dyna_.stop();
    wall_s_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
}

int DynaAgent::begin_episode(const StateVec& s0, bool test_trial, rt::Rng& rng) noexcept {
    dyna_.set_paused(!plans_in(test_trial));
    const int a = sarsa_.begin_episode(s0, test_trial, rng);
    if (!test_trial) dyna_.note_current_state(s0);
    return a;
}

int DynaAgent::step(double r, const StateVec& s_next, bool terminal, rt::Rng& rng) noexcept {
    const int a = choose(r, s_next, terminal, rng);
    learn();
    return a;
}

int DynaAgent::choose(double r, const StateVec& s_next, bool terminal, rt::Rng& rng) noexcept {
    const int a = sarsa_.choose(r, s_next, terminal, rng);
    if (!terminal) dyna_.note_current_state(s_next);
    return a;
}

void DynaAgent::end_episode(bool timeout) noexcept { sarsa_.end_episode(timeout); }

void DynaAgent::tick(const TickInfo& info) noexcept {
    if (!plans_in(info.test_trial)) return;
    if (!info.test_trial) ++learning_ticks_;
    ++planned_ticks_;
    dyna_.control_step(k_);
}

void DynaAgent::on_start_state(const StateVec& s0, bool test_trial) noexcept {
    dyna_.offer_start_state(s0, test_trial);
}

void DynaAgent::on_transition(const Transition& t, bool test_trial) noexcept {
    dyna_.offer_transition(t, test_trial);
}

AgentStats DynaAgent::stats() const noexcept {
    AgentStats s = sarsa_.stats();
    const DynaStats d = dyna_.stats();
    s.planning_updates = d.planning_updates;
    const double wall = wall_s_ > 0 ? wall_s_
                                    : std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
    s.add_extra("updates_per_s", wall > 0 ? static_cast<double>(d.planning_updates) / wall : 0.0);
    // Planning steps per learning control step (test trials get none unless plan_in_test_trials).
    s.add_extra("k_per_step", learning_ticks_ ? static_cast<double>(d.planning_steps) / learning_ticks_ : 0.0);
    // Per control step the planners ran in: the K a lockstep run repeats (the same as k_per_step
    // unless the planners go on in test trials).
    s.add_extra("k_per_planned_step", planned_ticks_ ? static_cast<double>(d.planning_steps) / planned_ticks_ : 0.0);
    // Planning CPU seconds per second of control time planned in: with lockstep timing and one
    // planner, at most 1 if one core of this machine makes K per control step in real time.
    const double planned_s = static_cast<double>(planned_ticks_) * dyna_.problem().control_step_s;
    s.add_extra("planning_cpu_per_s", planned_s > 0 ? d.planning_cpu_s / planned_s : 0.0);
    s.add_extra("model_size", static_cast<double>(d.model_size));
    s.add_extra("rebuilds", static_cast<double>(d.rebuilds));
    // How the planning episodes ended; the rest failed a prediction (failed_predictions also
    // counts the steps before the model could predict at all), left a range under
    // --plan-out-of-range end, or are still going.
    s.add_extra("planning_episodes", static_cast<double>(d.episodes));
    s.add_extra("terminal_episodes", static_cast<double>(d.terminals));
    s.add_extra("timeout_episodes", static_cast<double>(d.timeouts));
    s.add_extra("unreliable_episodes", static_cast<double>(d.unreliable));
    s.add_extra("failed_predictions", static_cast<double>(d.failed));
    s.add_extra("out_of_range_predictions", static_cast<double>(d.out_of_range));
    return s;
}

}  // namespace rtdyna::learner
