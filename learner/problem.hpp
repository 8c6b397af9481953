#pragma once
// What the learner knows of a task: dimensions, ranges, action set and Table I's parameters.
// learner/ never sees boards or buses; firmware_host/common fills a Problem from a board's task.
#include <array>
#include <cstdint>

#include "rt/rng.hpp"

namespace rtdyna::learner {

inline constexpr int kMaxStateDim = 6;   // cart-double-pole
inline constexpr int kMaxActionDim = 2;  // two-link: [tau1, tau2]
inline constexpr int kMaxActions = 9;    // two-link: 3 x 3

using StateVec = std::array<double, kMaxStateDim>;
using ActionVec = std::array<double, kMaxActionDim>;

struct Problem {
    const char* name = "";
    int state_dim = 0;
    int action_dim = 0;
    int action_count = 0;
    std::array<ActionVec, kMaxActions> actions{};  // physical value of each action index
    // Ranges used to normalise each dimension (Section III-D: "scaled to their maximum range").
    StateVec state_lo{}, state_hi{};
    std::array<bool, kMaxStateDim> periodic{};  // angle dimensions wrap at [-pi, pi)
    ActionVec action_lo{}, action_hi{};
    StateVec tile_width{};  // Table I
    // Table I
    double gamma = 0.97, lambda = 0.65, alpha = 0.2, epsilon = 0.05;
    // Initial Q(s,a): q_init + the mean of the tilings' uniform draws from [0, q_init_spread)
    // (see initialise_weights in q_function.hpp).
    double q_init = 0.0, q_init_spread = 0.0;
    double control_step_s = 0.03;
    double trial_s = 3.0;  // a trial ending here is a time-out, not a terminal state
};

// One experienced (or predicted) step. terminal means absorbing: no bootstrap from s_next.
struct Transition {
    StateVec s{};
    int a = 0;
    StateVec s_next{};
    double r = 0.0;
    bool terminal = false;
};

// The true system, used for accelerated experiments, and by planning variants that
// the paper compares against: a known reward function, a perfect model.
// Implementations are stateless (const) so that several threads may share one.
class Environment {
public:
    virtual ~Environment() = default;
    struct Step {
        StateVec s_next{};
        double r = 0.0;
        bool terminal = false;
    };
    // Draw a start state of the task's start distribution.
    virtual StateVec start(rt::Rng& rng) const noexcept = 0;
    // One control step from s under action index a.
    virtual Step step(const StateVec& s, int a) const noexcept = 0;
    // The task's reward and termination for (s, a) -> s_next, without stepping (known reward).
    virtual double reward(const StateVec& s, int a, const StateVec& s_next) const noexcept = 0;
    virtual bool terminal(const StateVec& s_next) const noexcept = 0;
};

}  // namespace rtdyna::learner
