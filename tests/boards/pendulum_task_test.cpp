#include <cmath>

#include "boards/common/angle.hpp"
#include "boards/pendulum/task.hpp"
#include "rt/rng.hpp"

#include <CppUTest/TestHarness.h>

using namespace rtdyna::boards;

TEST_GROUP(PendulumTask){};

TEST(PendulumTask, actions_are_minus_three_zero_three_volts_in_that_order) {
    const pendulum::SwingUpTask t;
    const TaskSpec& s = t.spec();
    CHECK_EQUAL(3, s.action_count);
    DOUBLES_EQUAL(-3.0, s.actions[0][0], 0.0);
    DOUBLES_EQUAL(0.0, s.actions[1][0], 0.0);
    DOUBLES_EQUAL(3.0, s.actions[2][0], 0.0);
    DOUBLES_EQUAL(0.03, s.control_step_s, 0.0);
    DOUBLES_EQUAL(3.0, s.trial_s, 0.0);
    DOUBLES_EQUAL(0.97, s.gamma, 0.0);
    DOUBLES_EQUAL(kPi / 10, s.tile_width[0], 1e-15);
}

TEST(PendulumTask, defaults_are_table_one_row_VA1_for_the_simulated_and_the_real_pendulum) {
    // Table I, row V-A1; Section V-B1 keeps the same parameters for the real pendulum.
    for (const char* name : {"pendulum", "pendulum-real"}) {
        const pendulum::SwingUpTask t(name);
        const TaskSpec& s = t.spec();
        STRCMP_EQUAL(name, s.name);
        DOUBLES_EQUAL(0.97, s.gamma, 0.0);
        DOUBLES_EQUAL(0.65, s.lambda, 0.0);
        DOUBLES_EQUAL(0.2, s.alpha, 0.0);
        DOUBLES_EQUAL(0.05, s.epsilon, 0.0);
        DOUBLES_EQUAL(kPi / 10, s.tile_width[0], 1e-15);
        DOUBLES_EQUAL(kPi, s.tile_width[1], 1e-15);
    }
}

TEST(PendulumTask, starts_hanging_down_at_rest) {
    const pendulum::SwingUpTask t;
    rtdyna::rt::Rng rng(3);
    const TaskState s = t.start(rng);
    DOUBLES_EQUAL(-kPi, s[0], 0.0);  // pi, wrapped
    DOUBLES_EQUAL(0.0, s[1], 0.0);
}

TEST(PendulumTask, reward_at_known_states) {
    const pendulum::SwingUpTask t;
    const TaskState any{};
    DOUBLES_EQUAL(0.0, t.reward(any, 1, TaskState{0.0, 0.0}), 0.0);           // upright, at rest, u = 0
    DOUBLES_EQUAL(-9.0, t.reward(any, 0, TaskState{0.0, 0.0}), 1e-12);        // u = -3 V costs u^2
    DOUBLES_EQUAL(-9.0, t.reward(any, 2, TaskState{0.0, 0.0}), 1e-12);        // symmetric in u
    DOUBLES_EQUAL(-5.0 * kPi * kPi, t.reward(any, 1, TaskState{-kPi, 0.0}), 1e-12);
    DOUBLES_EQUAL(-5.0 * 0.25 - 0.1 * 100.0, t.reward(any, 1, TaskState{0.5, -10.0}), 1e-12);
}

TEST(PendulumTask, never_terminates_and_a_step_moves_the_plant) {
    const pendulum::SwingUpTask t;
    rtdyna::rt::Rng rng(1);
    TaskState s = t.start(rng);
    for (int k = 0; k < 100; ++k) {  // one 3 s trial: ends by time-out only
        const TaskStep st = t.step(s, 2);
        CHECK(st.error == TaskError::ok);
        CHECK_FALSE(st.terminal);
        s = st.s_next;
    }
    CHECK(std::fabs(wrap_angle(s[0] - kPi)) > 0.1);
}

TEST(PendulumTask, bad_action_and_bad_state_are_reported_by_name) {
    const pendulum::SwingUpTask t;
    const TaskStep a = t.step(TaskState{0.1, 0.0}, 3);
    CHECK(a.error == TaskError::bad_action);
    CHECK(a.terminal);
    DOUBLES_EQUAL(0.1, a.s_next[0], 0.0);
    const TaskStep b = t.step(TaskState{std::nan(""), 0.0}, 1);
    CHECK(b.error == TaskError::non_finite);
    const double three[3] = {0, 0, 0};
    CHECK(t.check_state(three, 3) == TaskError::bad_state_size);
    STRCMP_EQUAL("action index out of range", to_string(TaskError::bad_action));
}
