#include "learner/experiment.hpp"

#include <chrono>
#include <cmath>

namespace rtdyna::learner {

namespace {
uint64_t mix64(uint64_t z) noexcept {
    z += 0x9E3779B97F4A7C15ull;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}
}  // namespace

uint64_t run_seed(uint64_t base_seed, int run_index) noexcept {
    return mix64(base_seed * 0x100000001B3ull + static_cast<uint64_t>(run_index) + 1);
}

int steps_per_trial(const Problem& p) noexcept {
    if (!(p.control_step_s > 0.0)) return 1;
    const double n = std::round(p.trial_s / p.control_step_s);
    return n < 1.0 ? 1 : static_cast<int>(n);
}

double run_episode(const Problem& p, const Environment& env, Agent& agent, const StateVec& s0,
                   bool test_trial, rt::Rng& agent_rng, TickInfo& tick, int* steps_out) {
    const int max_steps = steps_per_trial(p);
    tick.test_trial = test_trial;
    StateVec s = s0;
    int a = agent.begin_episode(s, test_trial, agent_rng);
    agent.tick(tick);
    double ret = 0.0;
    int k = 0;
    bool terminal = false;
    while (k < max_steps) {
        const Environment::Step st = env.step(s, a);
        ++k;
        ++tick.control_step;
        if (!test_trial) {
            // From an integer count: summing dt would drift (0.03 is not a binary fraction).
            ++tick.learning_steps;
            tick.sim_time_s = static_cast<double>(tick.learning_steps) * p.control_step_s;
        }
        ret += st.r;
        terminal = st.terminal;
        a = agent.step(st.r, st.s_next, terminal, agent_rng);
        if (terminal) break;
        agent.tick(tick);
        s = st.s_next;
    }
    agent.end_episode(!terminal);
    if (steps_out) *steps_out = k;
    return ret;
}

RunResult run_experiment(const Problem& p, const Environment& env, Agent& agent,
                         const ExperimentConfig& cfg,
                         const std::function<void(const CurvePoint&)>& on_test) {
    const auto t0 = std::chrono::steady_clock::now();
    RunResult out;
    TrialStarts starts(env, cfg.seed);
    rt::Rng agent_rng(cfg.seed ^ 0xA5A5A5A55A5A5A5Aull);
    TickInfo tick;
    const double trial_s = steps_per_trial(p) * p.control_step_s;
    out.curve.reserve(static_cast<std::size_t>(cfg.max_time_s / (trial_s > 0 ? trial_s : 1.0)) + 16);
    int consecutive = 0;
    int after_rise = -1;
    agent.start();
    while (tick.sim_time_s + 1e-9 < cfg.max_time_s) {
        // Learning trial.
        run_episode(p, env, agent, starts.next(), false, agent_rng, tick);
        ++out.learning_trials;
        // Test trial (epsilon = 0, no learning), from the same start distribution.
        const double ret = run_episode(p, env, agent, starts.next(), true, agent_rng, tick);
        const CurvePoint pt{tick.sim_time_s, ret};
        out.curve.push_back(pt);
        if (on_test) on_test(pt);
        if (cfg.stop_after_rise_trials >= 0) {
            if (after_rise >= 0) {
                if (++after_rise > cfg.stop_after_rise_trials) break;
            } else {
                consecutive = ret >= cfg.rise_threshold ? consecutive + 1 : 0;
                if (consecutive >= 3) after_rise = 0;
            }
        }
    }
    agent.stop();
    out.sim_time_s = tick.sim_time_s;
    out.stats = agent.stats();
    out.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return out;
}

}  // namespace rtdyna::learner
