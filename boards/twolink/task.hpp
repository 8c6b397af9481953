#pragma once
// Two-link manipulator tasks on the plant of physics.hpp.
//
// "twolink" (Section V-A2, Table I row V-A2): balance the arm straight.
//   actions: index 3*i1 + i2 with tau1 = {-1.5, 0, 1.5}[i1] Nm, tau2 = {-1, 0, 1}[i2] Nm;
//   control step 0.05 s, 3 s trials, s0 = [eta1, 0, eta2, 0] with eta uniform in [0, 2 pi)
//   (wrapped to [-pi, pi)); r = -5 th1^2 - 0.05 thd1^2 - 5 th2^2 - 0.05 thd2^2 on s_next;
//   no terminal state.
// "twolink-grl": the same with the angles weighted 1 (BalanceConfig::angle_weight), as the
//   authors' own code computes it (grl, TwoLinkManipulatorBalancingTask::evaluate): only that
//   weight reproduces Table II's two-link end performance (docs/RESULTS.md).
//
// "twolink-pickplace" (Section V-B2, same Table I row): move from the pick position
//   s0 = [-pi/4, 0, pi/4, 0] to the place position p = [pi/4, 0, -pi/4, 0].
//   actions: index 3*i1 + i2, tau_j = {-25, 0, 25}[i_j] % of the maximum torque (TaskConfig);
//   reward as above but centred on p; terminal with r = -100 when |theta1| or |theta2| exceeds the
//   1.25 rad workspace; terminal with the ordinary reward when the goal is reached (see
//   PickPlaceConfig for the tolerance).
#include "boards/common/task.hpp"
#include "boards/twolink/physics.hpp"

namespace rtdyna::boards::twolink {

struct BalanceConfig {
    const char* name = "twolink";
    const char* summary = "two-link manipulator (V-A2): horizontal arm, balance straight from a random pose, 3 s trials";
    double angle_weight = 5.0;  // on theta1^2 and theta2^2; 5 as printed in Section V-A2
    Config plant{};
};

class BalanceTask final : public boards::Task {
public:
    explicit BalanceTask(const BalanceConfig& c = {}) noexcept;
    const TaskSpec& spec() const noexcept override { return spec_; }
    const boards::Plant& plant() const noexcept override { return plant_; }
    TaskState start(rt::Rng& rng) const noexcept override;
    double reward(const TaskState& s, int a, const TaskState& s_next) const noexcept override;
    bool terminal(const TaskState& s_next) const noexcept override;

private:
    Plant plant_;
    TaskSpec spec_;
    double angle_weight_;
};

struct PickPlaceConfig {
    // Maximum torque of a Dynamixel RX-28 (stall torque 3.7 Nm at 18.5 V, ROBOTIS e-manual); the
    // actions are +-25 % of it, +-0.925 Nm, applied to the V-A2 arm model (the real arm's own
    // inertias are not published). Both joints use the same motor.
    double tau_max = 3.7;
    double action_fraction = 0.25;
    double workspace = 1.25;   // rad, |theta_j| beyond this is a failure (-100, terminal)
    double penalty = -100.0;
    // "Reached": every joint within goal_angle_tol of p and slower than goal_velocity_tol.
    // 0.1 rad is ~20 RX-28 encoder counts (0.29 deg each) and a third of a Table I tile width
    // (pi/10); requiring low speed makes it a placement rather than a fly-through.
    double goal_angle_tol = 0.1;       // rad
    double goal_velocity_tol = 0.5;    // rad/s
};

class PickPlaceTask final : public boards::Task {
public:
    explicit PickPlaceTask(const PickPlaceConfig& c = {}) noexcept;
    const TaskSpec& spec() const noexcept override { return spec_; }
    const boards::Plant& plant() const noexcept override { return plant_; }
    const PickPlaceConfig& config() const noexcept { return c_; }
    TaskState start(rt::Rng& rng) const noexcept override;
    double reward(const TaskState& s, int a, const TaskState& s_next) const noexcept override;
    bool terminal(const TaskState& s_next) const noexcept override;

    bool outside_workspace(const TaskState& s) const noexcept;
    bool at_goal(const TaskState& s) const noexcept;
    static constexpr double kGoal[4] = {0.78539816339744831, 0.0, -0.78539816339744831, 0.0};

private:
    static Config plant_config(const PickPlaceConfig& c) noexcept;
    PickPlaceConfig c_;
    Plant plant_;
    TaskSpec spec_;
};

}  // namespace rtdyna::boards::twolink
