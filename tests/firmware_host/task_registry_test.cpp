#include <cmath>
#include <string>

#include "firmware_host/common/task_registry.hpp"
#include "rt/rng.hpp"

#include <CppUTest/TestHarness.h>

using namespace rtdyna;

TEST_GROUP(TaskRegistry){};

TEST(TaskRegistry, every_task_is_found_by_its_name) {
    CHECK(!fw::all_tasks().empty());
    for (const fw::TaskEntry& e : fw::all_tasks()) {
        const fw::TaskEntry* f = fw::find_task(e.name);
        CHECK(f == &e);
        STRCMP_EQUAL(e.name, e.problem.name);
        CHECK(e.env != nullptr);
        CHECK(e.plant != nullptr);
        CHECK(e.task != nullptr);
    }
    CHECK_EQUAL(7u, fw::all_tasks().size());
    for (const char* n : {"pendulum", "twolink", "cartdoublepole", "cartpole", "pendulum-real", "twolink-pickplace"})
        CHECK_TEXT(fw::find_task(n) != nullptr, n);
}

TEST(TaskRegistry, an_unknown_name_gives_nullptr) {
    CHECK(fw::find_task("") == nullptr);
    CHECK(fw::find_task("pendulum ") == nullptr);
    CHECK(fw::find_task("segway") == nullptr);
}

TEST(TaskRegistry, problems_are_consistent_with_their_plants) {
    for (const fw::TaskEntry& e : fw::all_tasks()) {
        const learner::Problem& p = e.problem;
        const std::string n = e.name;
        CHECK_TEXT(p.state_dim == e.plant->state_dim(), n.c_str());
        CHECK_TEXT(p.action_dim == e.plant->input_dim(), n.c_str());
        CHECK_TEXT(p.action_count >= 2 && p.action_count <= learner::kMaxActions, n.c_str());
        for (int i = 0; i < p.state_dim; ++i) {
            CHECK_TEXT(p.state_lo[i] < p.state_hi[i], n.c_str());
            CHECK_TEXT(p.tile_width[i] > 0.0, n.c_str());
            if (p.periodic[i]) {
                CHECK_TEXT(e.plant->is_angle(i), n.c_str());
                DOUBLES_EQUAL(-M_PI, p.state_lo[i], 1e-12);
                DOUBLES_EQUAL(M_PI, p.state_hi[i], 1e-12);
            }
        }
        for (int a = 0; a < p.action_count; ++a)
            for (int j = 0; j < p.action_dim; ++j) {
                CHECK_TEXT(p.actions[a][j] >= p.action_lo[j] && p.actions[a][j] <= p.action_hi[j], n.c_str());
                CHECK_TEXT(p.actions[a][j] >= e.plant->input_min(j) && p.actions[a][j] <= e.plant->input_max(j),
                           n.c_str());
            }
        CHECK_TEXT(p.gamma > 0.0 && p.gamma < 1.0, n.c_str());
        CHECK_TEXT(p.lambda >= 0.0 && p.lambda <= 1.0, n.c_str());
        CHECK_TEXT(p.alpha > 0.0 && p.epsilon >= 0.0, n.c_str());
        CHECK_TEXT(p.control_step_s > 0.0 && p.trial_s > p.control_step_s, n.c_str());
    }
}

TEST(TaskRegistry, start_states_lie_inside_the_normalising_ranges) {
    rt::Rng rng(11);
    for (const fw::TaskEntry& e : fw::all_tasks())
        for (int k = 0; k < 200; ++k) {
            const learner::StateVec s = e.env->start(rng);
            for (int i = 0; i < e.problem.state_dim; ++i) {
                CHECK_TEXT(s[i] >= e.problem.state_lo[i], e.name);
                CHECK_TEXT(e.problem.periodic[i] ? s[i] < e.problem.state_hi[i] : s[i] <= e.problem.state_hi[i],
                           e.name);
            }
        }
}

TEST(TaskRegistry, environment_step_agrees_with_the_board_task) {
    rt::Rng rng(5);
    for (const fw::TaskEntry& e : fw::all_tasks()) {
        const learner::StateVec s = e.env->start(rng);
        for (int a = 0; a < e.problem.action_count; ++a) {
            const learner::Environment::Step st = e.env->step(s, a);
            boards::TaskState bs{};
            for (int i = 0; i < learner::kMaxStateDim; ++i) bs[i] = s[i];
            const boards::TaskStep bt = e.task->step(bs, a);
            for (int i = 0; i < e.problem.state_dim; ++i) DOUBLES_EQUAL(bt.s_next[i], st.s_next[i], 0.0);
            DOUBLES_EQUAL(bt.r, st.r, 0.0);
            DOUBLES_EQUAL(e.env->reward(s, a, st.s_next), st.r, 0.0);
            CHECK_EQUAL(e.env->terminal(st.s_next), st.terminal);
        }
        const learner::Environment::Step bad = e.env->step(s, e.problem.action_count);
        CHECK_TEXT(bad.terminal, e.name);  // out-of-range index stops the trial, reads nothing outside
    }
}

TEST(TaskRegistry, problems_carry_the_papers_numbers) {
    const learner::Problem& pe = fw::find_task("pendulum")->problem;
    CHECK_EQUAL(2, pe.state_dim);
    CHECK_EQUAL(3, pe.action_count);
    DOUBLES_EQUAL(3.0, pe.actions[2][0], 0.0);
    DOUBLES_EQUAL(0.03, pe.control_step_s, 0.0);
    const learner::Problem& tl = fw::find_task("twolink")->problem;
    CHECK_EQUAL(9, tl.action_count);
    CHECK_EQUAL(2, tl.action_dim);
    DOUBLES_EQUAL(1.5, tl.actions[3 * 2 + 0][0], 0.0);
    DOUBLES_EQUAL(-1.0, tl.actions[3 * 2 + 0][1], 0.0);
    const learner::Problem& cdp = fw::find_task("cartdoublepole")->problem;
    CHECK_EQUAL(6, cdp.state_dim);
    DOUBLES_EQUAL(0.99, cdp.gamma, 0.0);
    DOUBLES_EQUAL(5.0, cdp.trial_s, 0.0);
    DOUBLES_EQUAL(20.0, cdp.q_init, 0.0);
    DOUBLES_EQUAL(1.0, cdp.q_init_spread, 0.0);
    DOUBLES_EQUAL(0.0, pe.q_init, 0.0);
    const learner::Problem& cp = fw::find_task("cartpole")->problem;
    CHECK_EQUAL(2, cp.action_count);
    DOUBLES_EQUAL(-10.0, cp.actions[0][0], 0.0);
    DOUBLES_EQUAL(10.0, cp.trial_s, 0.0);
    CHECK(cp.periodic[2] && !cp.periodic[0]);
    const learner::Problem& pp = fw::find_task("twolink-pickplace")->problem;
    DOUBLES_EQUAL(0.25 * 3.7, pp.actions[8][0], 1e-12);
    DOUBLES_EQUAL(1.25, pp.state_hi[0], 0.0);
}

TEST(TaskRegistry, terminal_steps_are_reported_with_their_penalty) {
    const fw::TaskEntry* cp = fw::find_task("cartpole");
    learner::StateVec s{2.39, 3.0, 0.0, 0.0, 0.0, 0.0};
    const learner::Environment::Step st = cp->env->step(s, 1);
    CHECK(st.terminal);
    DOUBLES_EQUAL(-1e4, st.r, 0.0);
    const fw::TaskEntry* pe = fw::find_task("pendulum-real");
    rt::Rng rng(1);
    learner::StateVec p = pe->env->start(rng);
    for (int k = 0; k < 100; ++k) {  // a whole trial: the pendulum never terminates (time-out only)
        const learner::Environment::Step t = pe->env->step(p, 2);
        CHECK_FALSE(t.terminal);
        p = t.s_next;
    }
}
