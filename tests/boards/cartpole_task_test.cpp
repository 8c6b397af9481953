#include <cmath>

#include "boards/cartpole/task.hpp"
#include "boards/common/angle.hpp"
#include "rt/rng.hpp"

#include <CppUTest/TestHarness.h>

using namespace rtdyna::boards;

TEST_GROUP(CartPoleTask){};

TEST(CartPoleTask, two_actions_and_table_one_parameters) {
    const cartpole::SwingUpTask t;
    const TaskSpec& s = t.spec();
    CHECK_EQUAL(2, s.action_count);
    DOUBLES_EQUAL(-10.0, s.actions[0][0], 0.0);
    DOUBLES_EQUAL(10.0, s.actions[1][0], 0.0);
    DOUBLES_EQUAL(0.05, s.control_step_s, 0.0);
    DOUBLES_EQUAL(10.0, s.trial_s, 0.0);
    DOUBLES_EQUAL(0.97, s.gamma, 0.0);
    DOUBLES_EQUAL(kPi / 20, s.tile_width[2], 1e-15);
    DOUBLES_EQUAL(kPi / 2, s.tile_width[3], 1e-15);
}

TEST(CartPoleTask, defaults_are_the_whole_table_one_row_VA4) {
    const cartpole::SwingUpTask t;
    const TaskSpec& s = t.spec();
    DOUBLES_EQUAL(0.97, s.gamma, 0.0);
    DOUBLES_EQUAL(0.65, s.lambda, 0.0);
    DOUBLES_EQUAL(0.2, s.alpha, 0.0);
    DOUBLES_EQUAL(0.05, s.epsilon, 0.0);
    const double widths[4] = {2.5, 2.5, kPi / 20, kPi / 2};
    for (int d = 0; d < 4; ++d) DOUBLES_EQUAL(widths[d], s.tile_width[std::size_t(d)], 1e-15);
}

TEST(CartPoleTask, starts_hanging_down_within_fifty_mrad) {
    const cartpole::SwingUpTask t;
    rtdyna::rt::Rng rng(9);
    for (int k = 0; k < 2000; ++k) {
        const TaskState s = t.start(rng);
        CHECK(s[2] >= -kPi && s[2] < kPi);
        CHECK(std::fabs(wrap_angle(s[2] - kPi)) <= 0.05);
        DOUBLES_EQUAL(0.0, s[0], 0.0);
        DOUBLES_EQUAL(0.0, s[1], 0.0);
        DOUBLES_EQUAL(0.0, s[3], 0.0);
    }
}

TEST(CartPoleTask, reward_at_known_states) {
    const cartpole::SwingUpTask t;
    const TaskState z{};
    DOUBLES_EQUAL(0.0, t.reward(z, 0, z), 0.0);
    DOUBLES_EQUAL(-1.0 - 0.1 * 4.0 - 2.0 - 0.1, t.reward(z, 0, TaskState{1.0, 1.0, -1.0, 2.0}), 1e-12);
    DOUBLES_EQUAL(-kPi * kPi, t.reward(z, 1, TaskState{0.0, 0.0, -kPi, 0.0}), 1e-12);
}

TEST(CartPoleTask, leaving_the_track_is_terminal_with_minus_ten_thousand) {
    const cartpole::SwingUpTask t;
    const TaskState in{2.4, 0.0, 0.0, 0.0}, out{2.41, 0.0, 0.0, 0.0}, out_neg{-2.41, 0.0, 0.0, 0.0};
    CHECK_FALSE(t.terminal(in));
    CHECK(t.terminal(out));
    CHECK(t.terminal(out_neg));
    DOUBLES_EQUAL(-1e4, t.reward(in, 1, out), 0.0);
    // Pushing one way for the whole trial runs off the track long before 10 s.
    rtdyna::rt::Rng rng(1);
    TaskState s = t.start(rng);
    int k = 0;
    TaskStep st;
    do {
        st = t.step(s, 1);
        s = st.s_next;
    } while (!st.terminal && ++k < 200);
    CHECK(st.terminal);
    CHECK(k < 100);
    DOUBLES_EQUAL(-1e4, st.r, 0.0);
}

TEST(CartPoleTask, a_full_trial_on_the_track_is_a_time_out_not_terminal) {
    const cartpole::SwingUpTask t;
    rtdyna::rt::Rng rng(4);
    TaskState s = t.start(rng);
    for (int k = 0; k < 200; ++k) {  // alternate pushes: the cart stays near the middle
        const TaskStep st = t.step(s, k % 2);
        CHECK_FALSE(st.terminal);
        s = st.s_next;
    }
}
