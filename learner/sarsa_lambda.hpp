#pragma once
// SARSA(lambda) with linear function approximation (Eqs. 4-5 in the gradient form of Eqs. 7-8),
// replacing eligibility traces truncated below 1e-4 (Section IV), epsilon-greedy (Eq. 2).
//
// Per real step (s, a) -> (r, s'):
//   delta = r - Q(s, a)                       if s' is terminal (absorbing: no bootstrap)
//   delta = r + gamma Q(s', a') - Q(s, a)     otherwise, a' ~ epsilon-greedy(s')   (Eq. 4)
//   theta += (alpha / g) delta e ;  e *= gamma lambda ; drop e < 1e-4        (Eq. 8, traces)
// where e_i = 1 for the features of (s, a) (replacing). A time-out is not terminal: the last step
// bootstraps, then end_episode() clears the traces.
//
// Real-time API: after construction nothing allocates; every call is noexcept.
#include <cstddef>
#include <cstdint>

#include "learner/agent.hpp"
#include "learner/eligibility_traces.hpp"
#include "learner/q_function.hpp"
#include "learner/weight_table.hpp"

namespace rtdyna::learner {

struct SarsaConfig {
    double gamma = 0.97, lambda = 0.65, alpha = 0.2, epsilon = 0.05;  // Table I defaults
    double trace_min = 1e-4;         // Section IV
    std::size_t trace_capacity = 0;  // 0: the bound EligibilityTraces::capacity_for(gamma*lambda)

    static SarsaConfig from(const Problem& p) noexcept {
        SarsaConfig c;
        c.gamma = p.gamma; c.lambda = p.lambda; c.alpha = p.alpha; c.epsilon = p.epsilon;
        return c;
    }
};

class SarsaLambda final : public Agent {
public:
    // Setup code. q (and its WeightTable) must outlive the agent. Throws std::invalid_argument
    // for gamma or lambda outside [0, 1], alpha < 0 or epsilon outside [0, 1].
    SarsaLambda(QFunction& q, const SarsaConfig& config);

    const char* name() const noexcept override { return "sarsa"; }

    // --- Control thread, real-time safe. ---
    int begin_episode(const StateVec& s0, bool test_trial, rt::Rng& rng) noexcept override;
    int step(double r, const StateVec& s_next, bool terminal, rt::Rng& rng) noexcept override;
    int choose(double r, const StateVec& s_next, bool terminal, rt::Rng& rng) noexcept override;
    void learn() noexcept override;
    void end_episode(bool timeout) noexcept override;
    AgentStats stats() const noexcept override;

    // Short forms for a learning episode.
    int begin(const StateVec& s0, rt::Rng& rng) noexcept { return begin_episode(s0, false, rng); }

    // Receives every start state and real transition (learning and test trials), or null.
    void set_experience_sink(ExperienceSink* sink) noexcept { sink_ = sink; }

    const SarsaConfig& config() const noexcept { return cfg_; }
    QFunction& q() noexcept { return *q_; }
    const EligibilityTraces& traces() const noexcept { return traces_; }
    // Last TD error (diagnostics).
    double last_delta() const noexcept { return last_delta_; }

private:
    QFunction* q_;
    SarsaConfig cfg_;
    EligibilityTraces traces_;
    ExperienceSink* sink_ = nullptr;
    bool test_ = false;
    bool in_episode_ = false;
    StateVec s_{};
    int a_ = 0;
    Features f_{};      // features of (s_, a_)
    // The update choose() left for learn(): the step (s, a) -> (r, s') with a's features and
    // the Q(s', a') that a' was chosen on.
    struct Pending {
        bool due = false, terminal = false;
        double r = 0.0, q_next = 0.0;
        Features f{};
    } pending_;
    double last_delta_ = 0.0;
    AgentStats stats_{};
};

// SARSA(lambda) with its own weight table and Q-function: what `learn --algo sarsa` runs, and
// the part a DYNA agent wraps (its planners build their own QFunction on table()).
class SarsaAgent final : public Agent {
public:
    // Setup code; throws std::invalid_argument like WeightTable, QFunction and SarsaLambda.
    // The weights start at the problem's initial Q (initialise_weights, drawn with init_seed).
    SarsaAgent(const Problem& p, std::size_t table_size, const SarsaConfig& c, std::uint64_t init_seed = 0)
        : table_(table_size), q_(p, table_), sarsa_(q_, c) {
        initialise_weights(table_, p, init_seed);
    }

    const char* name() const noexcept override { return "sarsa"; }
    int begin_episode(const StateVec& s0, bool test_trial, rt::Rng& rng) noexcept override {
        return sarsa_.begin_episode(s0, test_trial, rng);
    }
    int step(double r, const StateVec& s_next, bool terminal, rt::Rng& rng) noexcept override {
        return sarsa_.step(r, s_next, terminal, rng);
    }
    int choose(double r, const StateVec& s_next, bool terminal, rt::Rng& rng) noexcept override {
        return sarsa_.choose(r, s_next, terminal, rng);
    }
    void learn() noexcept override { sarsa_.learn(); }
    void end_episode(bool timeout) noexcept override { sarsa_.end_episode(timeout); }
    AgentStats stats() const noexcept override { return sarsa_.stats(); }

    WeightTable& table() noexcept { return table_; }
    QFunction& q() noexcept { return q_; }
    SarsaLambda& sarsa() noexcept { return sarsa_; }

private:
    WeightTable table_;
    QFunction q_;
    SarsaLambda sarsa_;
};

}  // namespace rtdyna::learner
