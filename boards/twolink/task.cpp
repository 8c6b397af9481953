#include "boards/twolink/task.hpp"

#include <cmath>

#include "boards/common/angle.hpp"

namespace rtdyna::boards::twolink {

namespace {

// Common to both tasks: 3 x 3 product action set (index 3*i1 + i2), Table I row V-A2, ranges.
void fill_common(TaskSpec& s, double t1, double t2) noexcept {
    s.state_dim = 4;
    s.action_dim = 2;
    s.action_count = 9;
    const double v1[3] = {-t1, 0.0, t1}, v2[3] = {-t2, 0.0, t2};
    for (int i1 = 0; i1 < 3; ++i1)
        for (int i2 = 0; i2 < 3; ++i2) s.actions[3 * i1 + i2] = {v1[i1], v2[i2]};
    s.action_lo = {-t1, -t2};
    s.action_hi = {t1, t2};
    // Velocities: the plant saturates them at +-2 pi rad/s (Section III-D), so that is the range.
    s.state_lo = {-kPi, -kTwoPi, -kPi, -kTwoPi};
    s.state_hi = {kPi, kTwoPi, kPi, kTwoPi};
    s.periodic = {true, false, true, false};
    s.tile_width = {kPi / 10.0, kPi, kPi / 10.0, kPi};  // Table I
    s.gamma = 0.98;
    s.lambda = 0.92;
    s.alpha = 0.4;
    s.epsilon = 0.05;
    s.control_step_s = 0.05;
    s.trial_s = 3.0;
}

}  // namespace

BalanceTask::BalanceTask(const BalanceConfig& c) noexcept : plant_(c.plant), angle_weight_(c.angle_weight) {
    spec_.name = c.name;
    spec_.summary = c.summary;
    fill_common(spec_, 1.5, 1.0);
    spec_.terminal_penalty = 0.0;  // no terminal state
}

TaskState BalanceTask::start(rt::Rng& rng) const noexcept {
    // eta uniform in [0, 2 pi), wrapped: uniform over [-pi, pi) as well.
    return TaskState{wrap_angle(rng.uniform(0.0, kTwoPi)), 0.0, wrap_angle(rng.uniform(0.0, kTwoPi)), 0.0};
}

// On the state reached (see pendulum/task.cpp for why s_next). Any thread.
double BalanceTask::reward(const TaskState&, int, const TaskState& n) const noexcept {
    return -angle_weight_ * (n[0] * n[0] + n[2] * n[2]) - 0.05 * (n[1] * n[1] + n[3] * n[3]);
}

bool BalanceTask::terminal(const TaskState&) const noexcept { return false; }

Config PickPlaceTask::plant_config(const PickPlaceConfig& c) noexcept {
    Config p;
    p.tau1_max = c.tau_max;
    p.tau2_max = c.tau_max;
    return p;
}

PickPlaceTask::PickPlaceTask(const PickPlaceConfig& c) noexcept : c_(c), plant_(plant_config(c)) {
    spec_.name = "twolink-pickplace";
    spec_.summary =
        "two-link pick-and-place (V-B2): +-25% torque, [-pi/4,0,pi/4,0] to [pi/4,0,-pi/4,0], -100 outside 1.25 rad";
    const double t = c.action_fraction * c.tau_max;
    fill_common(spec_, t, t);
    // Angles never wrap in this task (it fails at 1.25 rad), so they are not periodic for the learner
    // and their range is the workspace.
    spec_.state_lo[0] = spec_.state_lo[2] = -c.workspace;
    spec_.state_hi[0] = spec_.state_hi[2] = c.workspace;
    spec_.periodic = {false, false, false, false};
    spec_.terminal_penalty = c.penalty;
}

TaskState PickPlaceTask::start(rt::Rng&) const noexcept { return TaskState{-kPi / 4.0, 0.0, kPi / 4.0, 0.0}; }

bool PickPlaceTask::outside_workspace(const TaskState& n) const noexcept {
    return !(std::fabs(n[0]) <= c_.workspace && std::fabs(n[2]) <= c_.workspace);
}

bool PickPlaceTask::at_goal(const TaskState& n) const noexcept {
    return std::fabs(n[0] - kGoal[0]) <= c_.goal_angle_tol && std::fabs(n[2] - kGoal[2]) <= c_.goal_angle_tol &&
           std::fabs(n[1]) <= c_.goal_velocity_tol && std::fabs(n[3]) <= c_.goal_velocity_tol;
}

// Any thread. Failure replaces the ordinary reward by the penalty; reaching the goal keeps it.
double PickPlaceTask::reward(const TaskState&, int, const TaskState& n) const noexcept {
    if (outside_workspace(n)) return c_.penalty;
    const double e1 = n[0] - kGoal[0], e2 = n[2] - kGoal[2];
    return -5.0 * e1 * e1 - 0.05 * n[1] * n[1] - 5.0 * e2 * e2 - 0.05 * n[3] * n[3];
}

bool PickPlaceTask::terminal(const TaskState& n) const noexcept { return outside_workspace(n) || at_goal(n); }

}  // namespace rtdyna::boards::twolink
