#include <chrono>
#include <cmath>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "chain_mdp.hpp"
#include "learner/llfqi.hpp"
#include "model_fixtures.hpp"
#include "rt/alloc_guard.hpp"
#include "rt/rng.hpp"

#include <CppUTest/TestHarness.h>

using namespace rtdyna::learner;

namespace {
using testing::constant_cost_problem;

std::unique_ptr<LlfqiAgent> make(const Problem& p, LlfqiTiming timing, uint64_t k, int threads = 1, uint64_t seed = 1) {
    LlfqiConfig cfg = testing::llfqi_test_config(timing);
    cfg.k_per_step = k;
    cfg.evaluators = threads;
    cfg.seed = seed;
    std::string err;
    auto a = make_llfqi(p, cfg, &err);
    CHECK_TRUE_TEXT(a != nullptr, err.c_str());
    return a;
}

using testing::drive;
}  // namespace

TEST_GROUP(Llfqi){};

TEST(Llfqi, evaluation_updates_converge_to_the_fixed_point_of_a_constant_cost) {
    const Problem p = constant_cost_problem();
    auto agent = make(p, LlfqiTiming::inline_, 200);
    drive(*agent, p, 1500, 3);
    // The first tick finds no sample to refresh; every later one makes exactly K updates.
    CHECK_EQUAL(1499u * 200u, agent->stats().planning_updates);
    // Q = Σ γ^t (-1) = -1 / (1 - γ) = -10 everywhere, every action.
    for (double x : {-0.8, -0.3, 0.0, 0.4, 0.9}) {
        double q[3];
        agent->action_values(StateVec{x}, q);
        for (double v : q) DOUBLES_EQUAL(-10.0, v, 0.05);
    }
}

TEST(Llfqi, learns_the_chain_mdp_well_enough_to_walk_to_the_goal) {
    // States 0..5, "right" from 5 reaches the absorbing goal, -1 per step (tests/learner/chain_mdp.hpp).
    const Problem p = chain::problem(6);
    chain::Env env(6);
    auto agent = make(p, LlfqiTiming::inline_, 100);
    rtdyna::rt::Rng rng(5);
    TickInfo info;
    agent->start();
    for (int ep = 0; ep < 60; ++ep) {
        StateVec s = env.start(rng);
        int a = agent->begin_episode(s, false, rng);
        for (int t = 0; t < 100; ++t) {
            agent->tick(info);
            const auto st = env.step(s, a);
            a = agent->step(st.r, st.s_next, st.terminal, rng);
            s = st.s_next;
            if (st.terminal) break;
        }
        agent->end_episode(false);
    }
    // Greedy test episode: reaches the goal in the minimum 6 steps.
    StateVec s = env.start(rng);
    int a = agent->begin_episode(s, true, rng);
    int steps = 0;
    bool reached = false;
    for (; steps < 30 && !reached; ++steps) {
        const auto st = env.step(s, a);
        reached = st.terminal;
        a = agent->step(st.r, st.s_next, st.terminal, rng);
        s = st.s_next;
    }
    agent->end_episode(!reached);
    agent->stop();
    CHECK_TRUE(reached);
    CHECK_EQUAL(6, steps);
}

TEST(Llfqi, lockstep_with_one_evaluator_is_deterministic) {
    const Problem p = constant_cost_problem();
    auto a1 = make(p, LlfqiTiming::lockstep, 50, 1, 7);
    auto a2 = make(p, LlfqiTiming::lockstep, 50, 1, 7);
    const auto x = drive(*a1, p, 600, 11);
    const auto y = drive(*a2, p, 600, 11);
    CHECK(x == y);
    CHECK_EQUAL(599u * 50u, a1->stats().planning_updates);
}

TEST(Llfqi, free_running_evaluators_keep_updating_across_rebuilds) {
    const Problem p = constant_cost_problem();
    auto agent = make(p, LlfqiTiming::free, 0, 2);
    rtdyna::rt::Rng rng(12);
    TickInfo info;
    agent->start();
    StateVec s{0.2};
    int a = agent->begin_episode(s, false, rng);
    uint64_t before_last_rebuilds = 0;
    for (int i = 0; i < 400; ++i) {
        agent->tick(info);  // nothing once started: the rebuild thread publishes new trees
        a = agent->step(-1.0, StateVec{rng.uniform(-1, 1)}, false, rng);
        if (i == 300) before_last_rebuilds = agent->stats().planning_updates;
        std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
    agent->end_episode(true);
    agent->stop();
    const AgentStats st = agent->stats();
    CHECK(before_last_rebuilds > 0);
    CHECK(st.planning_updates > before_last_rebuilds);
    (void)a;
}

TEST(Llfqi, an_agent_step_and_an_evaluation_allocate_nothing_between_rebuilds) {
    if (!rtdyna::rt::alloc_counting_active()) return;
    const Problem p = constant_cost_problem();
    LlfqiConfig cfg;
    cfg.timing = LlfqiTiming::inline_;
    cfg.k_per_step = 20;
    cfg.capacity = 4000;
    cfg.rebuild_every_s = 1e9;  // the first tree only
    cfg.rebuild_fraction = 1e9;
    auto agent = make_llfqi(p, cfg);
    rtdyna::rt::Rng rng(13);
    TickInfo info;
    StateVec s{0.1};
    int a = agent->begin_episode(s, false, rng);
    agent->tick(info);
    a = agent->step(-1.0, s, false, rng);
    agent->tick(info);  // builds the first tree
    rtdyna::rt::AllocGuard guard;
    for (int i = 0; i < 500; ++i) {
        agent->tick(info);
        a = agent->step(-1.0, StateVec{rng.uniform(-1, 1)}, false, rng);
    }
    CHECK_EQUAL(0u, guard.allocs().allocations());
    (void)a;
}

namespace {
double extra(const AgentStats& s, const char* name) {
    const AgentStats::Extra* e = s.find_extra(name);
    return e ? e->value : -1;
}
}  // namespace

TEST(Llfqi, free_timing_rebuilds_on_its_own_thread_while_the_agent_allocates_nothing) {
    const Problem p = constant_cost_problem();
    LlfqiConfig cfg = testing::llfqi_test_config(LlfqiTiming::free);
    cfg.evaluators = 2;
    cfg.rebuild_every_s = p.control_step_s;  // one new sample of experience...
    cfg.rebuild_fraction = 0.1;              // ... and a tenth more rows: a rebuild every 200 steps
    std::string err;
    auto agent = make_llfqi(p, cfg, &err);
    CHECK_TRUE_TEXT(agent != nullptr, err.c_str());
    rtdyna::rt::Rng rng(21);
    TickInfo info;
    agent->start();  // threads: allocates, before the guard

    // The agent's side, as on the control thread: begin_episode / step / tick only. Every 200
    // steps it waits (sleeping, no allocation) for the rebuild thread to publish a new tree, so
    // that the guarded stretch spans several rebuilds whatever the machine's speed.
    rtdyna::rt::AllocGuard guard;
    StateVec s{rng.uniform(-1, 1)};
    int a = agent->begin_episode(s, false, rng);
    double rebuilds = 0;
    bool valid = true;  // no CppUTest macro inside the guarded stretch
    for (int i = 1; i <= 2000; ++i) {
        agent->tick(info);
        if (i % 50 == 0) {
            agent->end_episode(true);
            s = StateVec{rng.uniform(-1, 1)};
            a = agent->begin_episode(s, false, rng);
        } else {
            s = StateVec{rng.uniform(-1, 1)};
            a = agent->step(-1.0, s, false, rng);
        }
        valid = valid && a >= 0 && a < p.action_count;
        double q[kMaxActions];
        agent->action_values(s, q);
        for (int k = 0; k < p.action_count; ++k) valid = valid && std::isfinite(q[k]);
        if (i % 200 == 0) {
            for (int w = 0; w < 20000 && extra(agent->stats(), "rebuilds") <= rebuilds; ++w)
                std::this_thread::sleep_for(std::chrono::microseconds(500));
            rebuilds = extra(agent->stats(), "rebuilds");
        }
    }
    agent->end_episode(true);
    const rtdyna::rt::AllocStats allocs = guard.allocs();

    // Let the evaluators converge on the final caches (bounded by updates, not by time).
    const uint64_t want = agent->stats().planning_updates + 200u * 2000u;
    for (int w = 0; w < 60000 && agent->stats().planning_updates < want; ++w)
        std::this_thread::sleep_for(std::chrono::microseconds(500));
    agent->stop();

    if (rtdyna::rt::alloc_counting_active()) CHECK_EQUAL(0u, allocs.allocations());
    const AgentStats st = agent->stats();
    CHECK(extra(st, "rebuilds") >= 8);  // one per 200 steps after the first few
    DOUBLES_EQUAL(2000 - 2000 / 50, extra(st, "samples"), 0);
    CHECK(st.planning_updates >= want);
    // Valid actions and finite Q̂ while trees were swapped under the agent; every target and the
    // readout (on the last tree) reach the fixed point -1 / (1 - γ) = -10.
    CHECK_TRUE(valid);
    for (std::size_t j = 0; j < agent->samples(); ++j) DOUBLES_EQUAL(-10.0, agent->target_value(j), 0.05);
    for (int k = 0; k <= 80; ++k) {
        double q[3];
        agent->action_values(StateVec{-1.0 + 0.025 * k}, q);
        for (double v : q) DOUBLES_EQUAL(-10.0, v, 0.05);
    }
}

TEST(Llfqi, samples_appended_during_a_rebuild_reach_the_published_buffer) {
    // Exactly two trees: one over 100 samples built inline before start(), then one on the
    // rebuild thread once there are 200 (rebuild_fraction 1: the next would need twice as many,
    // never reached below 400). The second one waits 30 ms before publishing while the agent keeps
    // appending: those rows were fitted on the first tree, and must be in the buffer that is
    // published, with no later rebuild to repair them.
    const Problem p = constant_cost_problem();
    LlfqiConfig cfg = testing::llfqi_test_config(LlfqiTiming::free, 1000);
    cfg.evaluators = 1;
    cfg.rebuild_every_s = p.control_step_s;
    cfg.rebuild_fraction = 1.0;
    cfg.publish_delay_us = 30000;
    std::string err;
    auto agent = make_llfqi(p, cfg, &err);
    CHECK_TRUE_TEXT(agent != nullptr, err.c_str());
    rtdyna::rt::Rng rng(31);
    TickInfo info;
    int a = agent->begin_episode(StateVec{rng.uniform(-1, 1)}, false, rng);
    for (int i = 0; i < 100; ++i) a = agent->step(-1.0, StateVec{rng.uniform(-1, 1)}, false, rng);
    agent->tick(info);  // not started: the first tree, inline
    agent->start();
    for (int i = 0; i < 100; ++i) a = agent->step(-1.0, StateVec{rng.uniform(-1, 1)}, false, rng);
    // 200 samples: the rebuild thread starts the second tree. Keep appending, one per 0.5 ms,
    // until it is published (at most 150 more rows).
    std::size_t during = 0;
    while (extra(agent->stats(), "rebuilds") < 2 && agent->samples() < 350) {
        a = agent->step(-1.0, StateVec{rng.uniform(-1, 1)}, false, rng);
        ++during;
        std::this_thread::sleep_for(std::chrono::microseconds(500));
    }
    agent->end_episode(true);
    const std::size_t n = agent->samples();
    const uint64_t want = agent->stats().planning_updates + 300u * n;
    for (int w = 0; w < 60000 && agent->stats().planning_updates < want; ++w)
        std::this_thread::sleep_for(std::chrono::microseconds(500));
    agent->stop();
    DOUBLES_EQUAL(2, extra(agent->stats(), "rebuilds"), 0);
    CHECK(during > 10);  // rows were appended while the second tree was being built
    CHECK(agent->stats().planning_updates >= want);
    // Every row's target, including those, converged to -1 / (1 - γ): a lost row (an empty cache
    // in the published buffer) would be refreshed to -1 + γ · 0 = -1 for ever.
    for (std::size_t j = 0; j < n; ++j) DOUBLES_EQUAL(-10.0, agent->target_value(j), 0.05);
    (void)a;
}

TEST(Llfqi, refuses_an_unsupported_shape_by_name) {
    Problem p = testing::synthetic_problem(3);
    std::string err;
    CHECK(make_llfqi(p, LlfqiConfig{}, &err) == nullptr);
    CHECK(err.find("dim S = 3") != std::string::npos);
}
