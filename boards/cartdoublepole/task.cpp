#include "boards/cartdoublepole/task.hpp"

#include <cmath>

#include "boards/common/angle.hpp"

namespace rtdyna::boards::cartdoublepole {

BalanceTask::BalanceTask(const TaskConfig& c) noexcept : c_(c), plant_(c.plant) {
    TaskSpec& s = spec_;
    s.name = "cartdoublepole";
    s.summary = "cart-double-pole balancing (V-A3): F in {-20,0,20} N, +1 per step inside the bounds, 5 s trials";
    s.state_dim = 6;
    s.action_dim = 1;
    s.action_count = 3;
    s.actions[0] = {-20.0, 0.0};
    s.actions[1] = {0.0, 0.0};
    s.actions[2] = {20.0, 0.0};
    s.action_lo = {-20.0, 0.0};
    s.action_hi = {20.0, 0.0};
    // The angles terminate at 0.7 rad, long before they could wrap: not periodic for the learner,
    // and their range is the termination bound.
    s.state_lo = {-c.x_limit, -c.xd_range, -c.angle_limit, -c.thd1_range, -c.angle_limit, -c.thd2_range};
    s.state_hi = {c.x_limit, c.xd_range, c.angle_limit, c.thd1_range, c.angle_limit, c.thd2_range};
    s.periodic = {false, false, false, false, false, false};
    s.tile_width = {2.5, 2.5, kPi / 40.0, kPi / 4.0, kPi / 40.0, kPi / 4.0};  // Table I
    s.gamma = 0.99;  // Table I (text: 0.97)
    s.lambda = 0.92;
    s.alpha = 0.2;
    s.epsilon = 0.02;
    s.control_step_s = 0.05;
    s.trial_s = 5.0;
    s.terminal_penalty = 0.0;  // failure ends the trial with r = 0
    // Optimistic start, as in the authors' own configuration of this task (grl,
    // cfg/cart_double_pole/sarsa.yaml: every weight uniform in [20, 21]; the paper prints no
    // value). With +1 per step, Q = 0 is pessimistic: tried actions look better than untried
    // ones and exploration stops early. Measured (docs/RESULTS.md, 25 SARSA(lambda) runs): rise
    // 6837 s (12/25 reached) with 0, 1798 s (25/25) with this, against Table II's 2424 s.
    s.q_init = 20.0;
    s.q_init_spread = 1.0;
}

TaskState BalanceTask::start(rt::Rng& rng) const noexcept {
    const double e = 0.005;
    return TaskState{rng.uniform(-e, e), 0.0, rng.uniform(-e, e), 0.0, rng.uniform(-e, e), 0.0};
}

// Any thread.
double BalanceTask::reward(const TaskState&, int, const TaskState& n) const noexcept { return terminal(n) ? 0.0 : 1.0; }

// Strict inequalities, as printed: on the bound counts as outside. NaN counts as outside.
bool BalanceTask::terminal(const TaskState& n) const noexcept {
    const bool inside = std::fabs(n[0]) < c_.x_limit && std::fabs(n[2]) < c_.angle_limit &&
                        std::fabs(n[4]) < c_.angle_limit;
    return !inside;
}

}  // namespace rtdyna::boards::cartdoublepole
