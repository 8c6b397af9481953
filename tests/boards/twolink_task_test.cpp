#include <cmath>

#include "boards/common/angle.hpp"
#include "boards/twolink/task.hpp"
#include "rt/rng.hpp"

#include <CppUTest/TestHarness.h>

using namespace rtdyna::boards;

TEST_GROUP(TwoLinkTask){};

TEST(TwoLinkTask, action_index_is_three_i1_plus_i2) {
    const twolink::BalanceTask t;
    const TaskSpec& s = t.spec();
    CHECK_EQUAL(9, s.action_count);
    const double t1[3] = {-1.5, 0.0, 1.5}, t2[3] = {-1.0, 0.0, 1.0};
    for (int i1 = 0; i1 < 3; ++i1)
        for (int i2 = 0; i2 < 3; ++i2) {
            DOUBLES_EQUAL(t1[i1], s.actions[3 * i1 + i2][0], 0.0);
            DOUBLES_EQUAL(t2[i2], s.actions[3 * i1 + i2][1], 0.0);
        }
    DOUBLES_EQUAL(0.05, s.control_step_s, 0.0);
    DOUBLES_EQUAL(3.0, s.trial_s, 0.0);
    DOUBLES_EQUAL(0.98, s.gamma, 0.0);
    DOUBLES_EQUAL(0.92, s.lambda, 0.0);
    DOUBLES_EQUAL(0.4, s.alpha, 0.0);
}

TEST(TwoLinkTask, defaults_are_table_one_row_VA2_for_balancing_and_pick_and_place) {
    // Table I, row V-A2; Section V-B2's pick-and-place keeps the same parameters.
    const twolink::BalanceTask balance;
    const twolink::PickPlaceTask pick;
    for (const TaskSpec* s : {&balance.spec(), &pick.spec()}) {
        DOUBLES_EQUAL(0.98, s->gamma, 0.0);
        DOUBLES_EQUAL(0.92, s->lambda, 0.0);
        DOUBLES_EQUAL(0.4, s->alpha, 0.0);
        DOUBLES_EQUAL(0.05, s->epsilon, 0.0);
        const double widths[4] = {kPi / 10, kPi, kPi / 10, kPi};
        for (int d = 0; d < 4; ++d) DOUBLES_EQUAL(widths[d], s->tile_width[std::size_t(d)], 1e-15);
        DOUBLES_EQUAL(0.05, s->control_step_s, 0.0);
        DOUBLES_EQUAL(3.0, s->trial_s, 0.0);
    }
}

TEST(TwoLinkTask, starts_at_rest_anywhere_on_the_circle) {
    const twolink::BalanceTask t;
    rtdyna::rt::Rng rng(2);
    double lo = 10, hi = -10;
    for (int k = 0; k < 2000; ++k) {
        const TaskState s = t.start(rng);
        for (int i : {0, 2}) {
            CHECK(s[i] >= -kPi && s[i] < kPi);
            lo = std::fmin(lo, s[i]);
            hi = std::fmax(hi, s[i]);
        }
        DOUBLES_EQUAL(0.0, s[1], 0.0);
        DOUBLES_EQUAL(0.0, s[3], 0.0);
    }
    CHECK(lo < -3.0 && hi > 3.0);  // covers the whole [0, 2 pi) after wrapping
}

TEST(TwoLinkTask, reward_at_known_states_and_no_terminal) {
    const twolink::BalanceTask t;
    const TaskState z{};
    DOUBLES_EQUAL(0.0, t.reward(z, 4, z), 0.0);
    DOUBLES_EQUAL(-5.0 - 0.05 * 4.0 - 5.0 * 0.25 - 0.05, t.reward(z, 0, TaskState{1.0, 2.0, -0.5, 1.0}), 1e-12);
    CHECK_FALSE(t.terminal(TaskState{3.0, 6.0, -3.0, -6.0}));
}

TEST(TwoLinkTask, the_grl_variant_weights_the_angles_one_and_keeps_the_rest) {
    const twolink::BalanceTask printed;
    const twolink::BalanceTask grl{{.name = "twolink-grl", .angle_weight = 1.0}};
    STRCMP_EQUAL("twolink-grl", grl.spec().name);
    DOUBLES_EQUAL(-1.0 - 0.05 * 4.0 - 0.25 - 0.05, grl.reward({}, 0, TaskState{1.0, 2.0, -0.5, 1.0}), 1e-12);
    DOUBLES_EQUAL(printed.spec().gamma, grl.spec().gamma, 0.0);
    DOUBLES_EQUAL(printed.spec().tile_width[0], grl.spec().tile_width[0], 0.0);
    CHECK_EQUAL(printed.spec().action_count, grl.spec().action_count);
}

TEST_GROUP(PickPlaceTask){};

TEST(PickPlaceTask, actions_are_a_quarter_of_the_maximum_torque) {
    const twolink::PickPlaceTask t;
    const TaskSpec& s = t.spec();
    const double tq = 0.25 * t.config().tau_max;
    DOUBLES_EQUAL(-tq, s.actions[0][0], 0.0);
    DOUBLES_EQUAL(-tq, s.actions[0][1], 0.0);
    DOUBLES_EQUAL(0.0, s.actions[4][0], 0.0);
    DOUBLES_EQUAL(tq, s.actions[5][1], 0.0);
    DOUBLES_EQUAL(tq, s.actions[8][0], 0.0);
    DOUBLES_EQUAL(t.config().tau_max, t.plant().input_max(1), 0.0);
}

TEST(PickPlaceTask, starts_at_pick_and_rewards_centre_on_place) {
    const twolink::PickPlaceTask t;
    rtdyna::rt::Rng rng(1);
    const TaskState s = t.start(rng);
    DOUBLES_EQUAL(-kPi / 4, s[0], 0.0);
    DOUBLES_EQUAL(kPi / 4, s[2], 0.0);
    const TaskState goal{kPi / 4, 0.0, -kPi / 4, 0.0};
    DOUBLES_EQUAL(0.0, t.reward(s, 4, goal), 1e-15);
    // At the start the reward is -5 (pi/2)^2 * 2.
    DOUBLES_EQUAL(-10.0 * (kPi / 2) * (kPi / 2), t.reward(s, 4, s), 1e-12);
    CHECK_FALSE(t.terminal(s));
}

TEST(PickPlaceTask, ends_at_the_goal_within_tolerance_and_slow) {
    const twolink::PickPlaceTask t;
    const double tol = t.config().goal_angle_tol, vtol = t.config().goal_velocity_tol;
    CHECK(t.terminal(TaskState{kPi / 4 + 0.9 * tol, 0.0, -kPi / 4 - 0.9 * tol, 0.9 * vtol}));
    CHECK_FALSE(t.terminal(TaskState{kPi / 4 + 1.1 * tol, 0.0, -kPi / 4, 0.0}));
    CHECK_FALSE(t.terminal(TaskState{kPi / 4, 1.1 * vtol, -kPi / 4, 0.0}));  // flying through
    // Reaching the goal is not penalised: the ordinary (near zero) reward.
    const TaskState g{kPi / 4 + 0.05, 0.0, -kPi / 4, 0.0};
    DOUBLES_EQUAL(-5.0 * 0.05 * 0.05, t.reward(g, 4, g), 1e-12);
}

TEST(PickPlaceTask, leaving_the_workspace_is_terminal_with_minus_100) {
    const twolink::PickPlaceTask t;
    const TaskState out1{1.26, 0.0, 0.0, 0.0}, out2{0.0, 0.0, -1.26, 0.0}, edge{1.25, 0.0, -1.25, 0.0};
    CHECK(t.terminal(out1));
    CHECK(t.terminal(out2));
    DOUBLES_EQUAL(-100.0, t.reward(edge, 0, out1), 0.0);
    DOUBLES_EQUAL(-100.0, t.reward(edge, 0, out2), 0.0);
    CHECK_FALSE(t.terminal(edge));  // on the boundary is still inside
    CHECK(t.terminal(TaskState{std::nan(""), 0.0, 0.0, 0.0}));
}

TEST(PickPlaceTask, full_torque_one_way_leaves_the_workspace_within_a_trial) {
    const twolink::PickPlaceTask t;
    rtdyna::rt::Rng rng(1);
    TaskState s = t.start(rng);
    bool ended = false;
    double r = 0.0;
    for (int k = 0; k < 60 && !ended; ++k) {
        const TaskStep st = t.step(s, 8);  // +25 %, +25 %: joint 2 runs out past +1.25 rad
        s = st.s_next;
        ended = st.terminal;
        r = st.r;
    }
    CHECK(ended);
    DOUBLES_EQUAL(-100.0, r, 0.0);
}
