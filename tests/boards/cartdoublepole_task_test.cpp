#include <cmath>

#include "boards/cartdoublepole/task.hpp"
#include "boards/common/angle.hpp"
#include "rt/rng.hpp"

#include <CppUTest/TestHarness.h>

using namespace rtdyna::boards;

TEST_GROUP(CartDoublePoleTask){};

TEST(CartDoublePoleTask, three_forces_and_table_one_gamma) {
    const cartdoublepole::BalanceTask t;
    const TaskSpec& s = t.spec();
    CHECK_EQUAL(3, s.action_count);
    DOUBLES_EQUAL(-20.0, s.actions[0][0], 0.0);
    DOUBLES_EQUAL(0.0, s.actions[1][0], 0.0);
    DOUBLES_EQUAL(20.0, s.actions[2][0], 0.0);
    DOUBLES_EQUAL(0.99, s.gamma, 0.0);  // Table I, not the text's 0.97
    DOUBLES_EQUAL(0.02, s.epsilon, 0.0);
    DOUBLES_EQUAL(5.0, s.trial_s, 0.0);
    DOUBLES_EQUAL(kPi / 40, s.tile_width[2], 1e-15);
}

TEST(CartDoublePoleTask, defaults_are_the_whole_table_one_row_VA3) {
    const cartdoublepole::BalanceTask t;
    const TaskSpec& s = t.spec();
    DOUBLES_EQUAL(0.99, s.gamma, 0.0);
    DOUBLES_EQUAL(0.92, s.lambda, 0.0);
    DOUBLES_EQUAL(0.2, s.alpha, 0.0);
    DOUBLES_EQUAL(0.02, s.epsilon, 0.0);
    DOUBLES_EQUAL(0.05, s.control_step_s, 0.0);
    const double widths[6] = {2.5, 2.5, kPi / 40, kPi / 4, kPi / 40, kPi / 4};
    for (int d = 0; d < 6; ++d) DOUBLES_EQUAL(widths[d], s.tile_width[std::size_t(d)], 1e-15);
}

TEST(CartDoublePoleTask, starts_optimistic_at_q_twenty_and_a_half_as_the_authors_configuration_does) {
    const cartdoublepole::BalanceTask t;
    DOUBLES_EQUAL(20.0, t.spec().q_init, 0.0);
    DOUBLES_EQUAL(1.0, t.spec().q_init_spread, 0.0);
}

TEST(CartDoublePoleTask, starts_within_five_milli_units_at_rest) {
    const cartdoublepole::BalanceTask t;
    rtdyna::rt::Rng rng(8);
    for (int k = 0; k < 2000; ++k) {
        const TaskState s = t.start(rng);
        for (int i : {0, 2, 4}) CHECK(std::fabs(s[i]) <= 0.005);
        for (int i : {1, 3, 5}) DOUBLES_EQUAL(0.0, s[i], 0.0);
    }
}

TEST(CartDoublePoleTask, reward_one_inside_zero_and_terminal_outside) {
    const cartdoublepole::BalanceTask t;
    const TaskState z{};
    DOUBLES_EQUAL(1.0, t.reward(z, 1, TaskState{2.3, 5.0, 0.69, -3.0, -0.69, 3.0}), 0.0);
    CHECK_FALSE(t.terminal(TaskState{2.3, 5.0, 0.69, -3.0, -0.69, 3.0}));
    const TaskState outs[] = {{2.4, 0, 0, 0, 0, 0}, {-2.5, 0, 0, 0, 0, 0}, {0, 0, 0.7, 0, 0, 0},
                              {0, 0, -0.71, 0, 0, 0}, {0, 0, 0, 0, 0.7, 0}, {0, 0, 0, 0, -1.0, 0}};
    for (const TaskState& o : outs) {
        CHECK(t.terminal(o));
        DOUBLES_EQUAL(0.0, t.reward(z, 1, o), 0.0);
    }
}

TEST(CartDoublePoleTask, doing_nothing_fails_and_a_time_out_is_not_terminal) {
    const cartdoublepole::BalanceTask t;
    rtdyna::rt::Rng rng(3);
    TaskState s = t.start(rng);
    int k = 0;
    TaskStep st;
    do {
        st = t.step(s, 1);
        s = st.s_next;
    } while (!st.terminal && ++k < 100);
    CHECK(st.terminal);  // unforced, the poles fall within the 5 s trial
    DOUBLES_EQUAL(0.0, st.r, 0.0);
    // Exactly upright at rest is an equilibrium: the whole 5 s pass without a terminal state.
    TaskState up{};
    for (int i = 0; i < 100; ++i) {
        const TaskStep u = t.step(up, 1);
        CHECK_FALSE(u.terminal);
        DOUBLES_EQUAL(1.0, u.r, 0.0);
        up = u.s_next;
    }
}
