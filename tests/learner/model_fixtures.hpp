#pragma once
// Small synthetic problems for the model tests (no plant: learner/ tests see no boards), and a
// driver that runs an agent on one of them.
#include <cmath>
#include <cstdint>
#include <vector>

#include "learner/agent.hpp"
#include "learner/llfqi.hpp"
#include "learner/problem.hpp"
#include "rt/rng.hpp"

namespace rtdyna::learner::testing {

// dim S = S states in [-1, 1] (the first periodic in [-π, π) when periodic0), A = 1 action in
// {-1, 0, 1} with range [-1, 1].
inline Problem synthetic_problem(int S, bool periodic0 = false) {
    Problem p;
    p.name = "synthetic";
    p.state_dim = S;
    p.action_dim = 1;
    p.action_count = 3;
    for (int a = 0; a < 3; ++a) p.actions[a] = {static_cast<double>(a - 1), 0.0};
    p.action_lo = {-1.0, 0.0};
    p.action_hi = {1.0, 0.0};
    for (int j = 0; j < S; ++j) {
        p.state_lo[j] = -1.0;
        p.state_hi[j] = 1.0;
        p.tile_width[j] = 0.2;
    }
    if (periodic0) {
        p.state_lo[0] = -M_PI;
        p.state_hi[0] = M_PI;
        p.periodic[0] = true;
        p.tile_width[0] = M_PI / 10;
    }
    return p;
}

// One state dimension in [-1, 1], s' = s, r = -1 forever: every LLFQI target converges to
// -1/(1-γ) = -10, which local linear regression reproduces exactly (a constant is in its span).
inline Problem constant_cost_problem() {
    Problem p = synthetic_problem(1);
    p.gamma = 0.9;
    p.epsilon = 0.1;
    p.control_step_s = 0.05;
    return p;
}

// Drives the agent on the constant-cost problem with random start states; returns its actions.
inline std::vector<int> drive(Agent& agent, const Problem& p, int steps, uint64_t seed) {
    rtdyna::rt::Rng rng(seed);
    std::vector<int> actions;
    TickInfo info;
    agent.start();
    StateVec s{rng.uniform(-1, 1)};
    int a = agent.begin_episode(s, false, rng);
    for (int i = 0; i < steps; ++i) {
        agent.tick(info);
        ++info.control_step;
        ++info.learning_steps;
        info.sim_time_s = info.learning_steps * p.control_step_s;
        actions.push_back(a);
        if (i % 50 == 49) {
            agent.end_episode(true);
            s = StateVec{rng.uniform(-1, 1)};
            a = agent.begin_episode(s, false, rng);
        } else {
            a = agent.step(-1.0, s, false, rng);
        }
    }
    agent.end_episode(true);
    agent.stop();
    return actions;
}

// LLFQI as the tests build it: the given timing, room for `capacity` samples, exact kNN (so a
// result does not depend on the tree's shape); everything else LlfqiConfig's defaults.
inline LlfqiConfig llfqi_test_config(LlfqiTiming timing, std::size_t capacity = 4000) {
    LlfqiConfig c;
    c.timing = timing;
    c.capacity = capacity;
    c.knn_eps = 0.0f;
    return c;
}

}  // namespace rtdyna::learner::testing
