#include <cmath>
#include <memory>
#include <stdexcept>
#include <vector>

#include "chain_mdp.hpp"
#include "learner/eligibility_traces.hpp"
#include "learner/experiment.hpp"
#include "learner/q_function.hpp"
#include "learner/sarsa_lambda.hpp"
#include "learner/weight_table.hpp"
#include "rt/alloc_guard.hpp"
#include "rt/rng.hpp"

#include <CppUTest/TestHarness.h>

using namespace rtdyna::learner;
using rtdyna::rt::Rng;

namespace {
// Runs `episodes` learning episodes of SARSA(lambda) on the chain (n states, start 0).
void learn_chain(SarsaLambda& agent, const Environment& env, int episodes, Rng& rng,
                 std::size_t* max_traces = nullptr) {
    for (int e = 0; e < episodes; ++e) {
        StateVec s = env.start(rng);
        int a = agent.begin(s, rng);
        for (int k = 0; k < 1000; ++k) {
            const auto st = env.step(s, a);
            a = agent.step(st.r, st.s_next, st.terminal, rng);
            if (max_traces && agent.traces().size() > *max_traces) *max_traces = agent.traces().size();
            if (st.terminal) break;
            s = st.s_next;
        }
        agent.end_episode(false);
    }
}

// Records every start state the agent is given, in order.
class StartRecorder final : public ExperienceSink {
public:
    void on_start_state(const StateVec& s0, bool test) noexcept override { starts.push_back({s0[0], test}); }
    void on_transition(const Transition&, bool) noexcept override {}
    std::vector<std::pair<double, bool>> starts;
};

// The chain, started at a random position.
class RandomStartChain final : public Environment {
public:
    explicit RandomStartChain(int n) : chain_(n), n_(n) {}
    StateVec start(Rng& rng) const noexcept override { return {std::floor(rng.uniform(0.0, double(n_)))}; }
    Step step(const StateVec& s, int a) const noexcept override { return chain_.step(s, a); }
    double reward(const StateVec& s, int a, const StateVec& n) const noexcept override { return chain_.reward(s, a, n); }
    bool terminal(const StateVec& s) const noexcept override { return chain_.terminal(s); }

private:
    chain::Env chain_;
    int n_;
};

class CountingSink final : public ExperienceSink {
public:
    void on_start_state(const StateVec&, bool) noexcept override { ++starts; }
    void on_transition(const Transition& t, bool test) noexcept override {
        ++transitions;
        if (t.terminal) ++terminals;
        if (test) ++test_transitions;
    }
    int starts = 0, transitions = 0, terminals = 0, test_transitions = 0;
};
}  // namespace

TEST_GROUP(QFunction){};

TEST(QFunction, update_moves_q_by_the_step_and_leaves_other_actions) {
    const Problem p = chain::problem(5);
    WeightTable w(1 << 16);
    QFunction q(p, w);
    Features f;
    q.coder().features({2.0}, 1, f);
    q.update(f, 0.8);
    DOUBLES_EQUAL(0.8, q.value({2.0}, 1), 1e-6);
    DOUBLES_EQUAL(0.0, q.value({2.0}, 0), 1e-12);
    DOUBLES_EQUAL(0.0, q.value({3.0}, 1), 1e-12);
    double v[2];
    q.values({2.0}, v);
    DOUBLES_EQUAL(0.0, v[0], 1e-12);
    DOUBLES_EQUAL(0.8, v[1], 1e-6);
}

TEST(QFunction, starts_every_value_at_the_problems_initial_q_and_spread) {
    Problem p = chain::problem(40, 3);
    p.q_init = 20.0;
    p.q_init_spread = 1.0;
    WeightTable w(1 << 16);
    initialise_weights(w, p, 7);
    QFunction q(p, w);
    double sum = 0.0, lo = 1e9, hi = -1e9;
    int n = 0;
    for (int s = 0; s < 40; ++s)
        for (int a = 0; a < 3; ++a) {
            const double v = q.value({static_cast<double>(s)}, a);
            sum += v;
            lo = std::fmin(lo, v);
            hi = std::fmax(hi, v);
            ++n;
        }
    // The sum of 16 weights of (20 + U[0,1)) / 16: inside [20, 21), mean 20.5 (sd of one value
    // 0.072, of the mean of 120 about 0.007).
    CHECK(lo >= 20.0 && hi < 21.0);
    DOUBLES_EQUAL(20.5, sum / n, 0.03);
    CHECK(hi - lo > 0.05);  // drawn, not one constant
    // The same seed draws the same table; another seed another one.
    WeightTable w2(1 << 16), w3(1 << 16);
    initialise_weights(w2, p, 7);
    initialise_weights(w3, p, 8);
    bool all_same = true, any_differs = false;
    for (std::size_t i = 0; i < w.size(); ++i) {
        all_same = all_same && w.load(i) == w2.load(i);
        any_differs = any_differs || w.load(i) != w3.load(i);
    }
    CHECK(all_same);
    CHECK(any_differs);
    // No spread: a constant; the default problem: zero.
    p.q_init_spread = 0.0;
    initialise_weights(w, p, 7);
    DOUBLES_EQUAL(20.0, q.value({3.0}, 2), 1e-5);
    initialise_weights(w, chain::problem(40, 3), 7);
    DOUBLES_EQUAL(0.0, q.value({3.0}, 2), 0.0);
}

TEST(QFunction, a_sarsa_agent_starts_at_its_problems_initial_q) {
    Problem p = chain::problem(5);
    p.q_init = 3.0;
    SarsaAgent agent(p, 1 << 12, SarsaConfig::from(p), 1);
    DOUBLES_EQUAL(3.0, agent.q().value({2.0}, 1), 1e-5);
}

TEST(QFunction, breaks_ties_at_random_and_follows_equation_two) {
    const Problem p = chain::problem(5, 3);
    WeightTable w(1 << 12);
    QFunction q(p, w);
    Rng rng(5);
    const double tie[3] = {1.0, 1.0, 0.5};
    int count[3] = {0, 0, 0};
    for (int i = 0; i < 6000; ++i) ++count[q.greedy(tie, rng)];
    CHECK(count[0] > 2700 && count[1] > 2700);
    LONGS_EQUAL(0, count[2]);
    // Eq. 2, eps = 0.3, |A| = 3: greedy 0.8, each other 0.1.
    const double clear[3] = {0.0, 2.0, 1.0};
    int c2[3] = {0, 0, 0};
    const int n = 30000;
    for (int i = 0; i < n; ++i) ++c2[q.epsilon_greedy(clear, 0.3, rng)];
    DOUBLES_EQUAL(0.8, double(c2[1]) / n, 0.015);
    DOUBLES_EQUAL(0.1, double(c2[0]) / n, 0.01);
    DOUBLES_EQUAL(0.1, double(c2[2]) / n, 0.01);
}

TEST_GROUP(EligibilityTraces){};

TEST(EligibilityTraces, bound_covers_the_truncation_horizon) {
    // (0.63)^20 = 9.7e-5 < 1e-4 <= 0.63^19: a trace lives through 20 decays at most.
    UNSIGNED_LONGS_EQUAL(16 * 21, EligibilityTraces::capacity_for(0.63, 1e-4));
    CHECK_THROWS(std::invalid_argument, EligibilityTraces(0));
}

TEST(EligibilityTraces, replaces_rather_than_accumulates_and_drops_below_the_minimum) {
    EligibilityTraces tr(64);
    WeightTable w(1 << 10);
    Features f;
    for (int t = 0; t < kTilings; ++t) f.idx[std::size_t(t)] = uint32_t(t);
    tr.set_replacing(f);
    tr.set_replacing(f);
    UNSIGNED_LONGS_EQUAL(16, tr.size());
    DOUBLES_EQUAL(1.0, tr.trace(3), 0.0);
    tr.update_and_decay(w, 0.5, 0.5, 0.2);  // w += 0.5 * 1; e -> 0.5
    DOUBLES_EQUAL(0.5, w.load(3), 1e-7);
    DOUBLES_EQUAL(0.5, tr.trace(3), 1e-7);
    tr.update_and_decay(w, 1.0, 0.5, 0.3);  // w += 1 * 0.5; e -> 0.25 < 0.3: dropped
    DOUBLES_EQUAL(1.0, w.load(3), 1e-7);
    UNSIGNED_LONGS_EQUAL(0, tr.size());
    DOUBLES_EQUAL(0.0, tr.trace(3), 0.0);
}

TEST(EligibilityTraces, evicts_the_smallest_trace_when_full) {
    EligibilityTraces tr(24);  // room for one and a half steps of 16 features
    WeightTable w(1 << 10);
    Features old_f, new_f;
    for (int t = 0; t < kTilings; ++t) {
        old_f.idx[std::size_t(t)] = uint32_t(t);
        new_f.idx[std::size_t(t)] = uint32_t(100 + t);
    }
    tr.set_replacing(old_f);
    tr.update_and_decay(w, 0.0, 0.5, 1e-4);  // old traces now 0.5
    tr.set_replacing(new_f);
    UNSIGNED_LONGS_EQUAL(24, tr.size());
    UNSIGNED_LONGS_EQUAL(8, tr.evictions());
    UNSIGNED_LONGS_EQUAL(24, tr.max_size_seen());
    // Every new (largest) trace is there; 8 of the old ones were evicted, 8 remain at 0.5.
    int old_left = 0;
    for (int t = 0; t < kTilings; ++t) {
        DOUBLES_EQUAL(1.0, tr.trace(uint32_t(100 + t)), 0.0);
        old_left += tr.trace(uint32_t(t)) == 0.5f;
    }
    LONGS_EQUAL(8, old_left);
}

TEST_GROUP(SarsaLambda){};

TEST(SarsaLambda, evaluates_a_fixed_chain_exactly) {
    // One action: SARSA(lambda) is TD(lambda) policy evaluation; V(i) = -(1 - g^(n-i)) / (1 - g).
    const int n = 5;
    Problem p = chain::problem(n, 2);
    p.action_count = 1;
    WeightTable w(1 << 16);
    QFunction q(p, w);
    SarsaConfig c = SarsaConfig::from(p);
    c.alpha = 0.3;
    SarsaLambda agent(q, c);
    chain::Env env(n);
    Rng rng(1);
    // The env's action 0 is "left": use a chain whose only action moves right.
    struct RightOnly final : Environment {
        chain::Env inner{5};
        StateVec start(Rng& r) const noexcept override { return inner.start(r); }
        Step step(const StateVec& s, int) const noexcept override { return inner.step(s, 1); }
        double reward(const StateVec&, int, const StateVec&) const noexcept override { return -1; }
        bool terminal(const StateVec& s) const noexcept override { return inner.terminal(s); }
    } right;
    learn_chain(agent, right, 400, rng);
    for (int i = 0; i < n; ++i)
        DOUBLES_EQUAL(-(1 - std::pow(0.9, n - i)) / (1 - 0.9), q.value({double(i)}, 0), 1e-3);
}

TEST(SarsaLambda, converges_on_a_chain_to_the_epsilon_greedy_values) {
    const int n = 6;
    const Problem p = chain::problem(n);
    WeightTable w(1 << 16);
    QFunction q(p, w);
    SarsaConfig c = SarsaConfig::from(p);
    c.alpha = 0.05;  // small: with exploration the targets are noisy
    SarsaLambda agent(q, c);
    chain::Env env(n);
    Rng rng(42);
    learn_chain(agent, env, 3000, rng);
    const auto expect = chain::q_epsilon_right(n, c.gamma, c.epsilon);
    for (int i = 0; i < n; ++i) {
        const auto& e = expect[std::size_t(i)];
        // The greedy action is right everywhere, and its value is Q^pi within a few percent.
        CHECK(q.value({double(i)}, 1) > q.value({double(i)}, 0));
        DOUBLES_EQUAL(e[1], q.value({double(i)}, 1), 0.05 * std::fabs(e[1]) + 0.05);
    }
    // A test trial (epsilon = 0) walks straight to the goal.
    TickInfo tick;
    int steps = 0;
    const double ret = run_episode(p, env, agent, {0.0}, true, rng, tick, &steps);
    LONGS_EQUAL(n, steps);
    DOUBLES_EQUAL(-n, ret, 0.0);
}

TEST(SarsaLambda, learns_the_same_weights_when_each_step_is_split_into_choose_and_learn) {
    // The controller sends a' between choose() and learn(); the learning must not change.
    const int n = 8;
    const Problem p = chain::problem(n);
    WeightTable w1(1 << 14), w2(1 << 14);
    QFunction q1(p, w1), q2(p, w2);
    SarsaLambda whole(q1, SarsaConfig::from(p)), split(q2, SarsaConfig::from(p));
    chain::Env env(n);
    Rng r1(9), r2(9);
    for (int e = 0; e < 50; ++e) {
        StateVec s = {0.0};
        int a1 = whole.begin(s, r1), a2 = split.begin(s, r2);
        for (int k = 0; k < 200; ++k) {
            LONGS_EQUAL(a1, a2);
            const auto st = env.step(s, a1);
            a1 = whole.step(st.r, st.s_next, st.terminal, r1);
            a2 = split.choose(st.r, st.s_next, st.terminal, r2);
            if (k % 7 != 3) split.learn();  // else: the next call must make the update itself
            if (st.terminal) break;
            s = st.s_next;
        }
        whole.end_episode(false);
        split.end_episode(false);
    }
    UNSIGNED_LONGS_EQUAL(whole.stats().td_updates, split.stats().td_updates);
    CHECK(whole.stats().td_updates > 100);
    for (std::size_t i = 0; i < w1.size(); ++i) CHECK_EQUAL(w1.load(i), w2.load(i));
}

TEST(SarsaLambda, does_not_learn_in_a_test_trial) {
    const Problem p = chain::problem(4);
    WeightTable w(1 << 12);
    QFunction q(p, w);
    SarsaLambda agent(q, SarsaConfig::from(p));
    chain::Env env(4);
    Rng rng(2);
    TickInfo tick;
    run_episode(p, env, agent, {0.0}, true, rng, tick);
    for (std::size_t i = 0; i < w.size(); ++i) CHECK_EQUAL(0.0f, w.load(i));
    UNSIGNED_LONGS_EQUAL(0, agent.stats().td_updates);
    CHECK(agent.stats().control_steps > 0);
}

TEST(SarsaLambda, does_not_bootstrap_from_a_terminal_state) {
    // Single step to an absorbing goal with reward -1: Q(s0, right) -> -1 exactly, whatever
    // value the (never-updated) weights of the terminal state would give.
    Problem p = chain::problem(1);
    p.lambda = 0.0;
    p.alpha = 1.0;
    p.epsilon = 0.0;
    WeightTable w(1 << 12);
    QFunction q(p, w);
    Features goal;
    for (int a = 0; a < 2; ++a) {
        q.coder().features({1.0}, a, goal);
        q.update(goal, 100.0);  // a large value where the goal's features are
    }
    SarsaLambda agent(q, SarsaConfig::from(p));
    Rng rng(3);
    agent.begin({0.0}, rng);
    Features f;
    q.coder().features({0.0}, 0, f);
    q.update(f, -5.0);  // make "right" (action 1) greedy
    agent.begin({0.0}, rng);
    agent.step(-1.0, {1.0}, true, rng);
    DOUBLES_EQUAL(-1.0, q.value({0.0}, 1), 1e-5);
}

TEST(SarsaLambda, keeps_traces_within_capacity_and_reports_experience) {
    const Problem p = chain::problem(30);
    WeightTable w(1 << 16);
    QFunction q(p, w);
    SarsaConfig c = SarsaConfig::from(p);
    c.gamma = 0.99;
    c.lambda = 0.95;
    c.epsilon = 0.5;  // wander a lot: many distinct traces
    SarsaLambda agent(q, c);
    CountingSink sink;
    agent.set_experience_sink(&sink);
    chain::Env env(30);
    Rng rng(7);
    std::size_t max_traces = 0;
    learn_chain(agent, env, 20, rng, &max_traces);
    CHECK(max_traces <= agent.traces().capacity());
    CHECK(max_traces > 100);  // the test did exercise long traces
    UNSIGNED_LONGS_EQUAL(0, agent.stats().trace_evictions);  // the default capacity is the bound
    LONGS_EQUAL(20, sink.starts);
    LONGS_EQUAL(20, sink.terminals);
    LONGS_EQUAL(int(agent.stats().control_steps), sink.transitions);

    // A deliberately small list is never exceeded either: it evicts.
    WeightTable w2(1 << 16);
    QFunction q2(p, w2);
    c.trace_capacity = 40;
    SarsaLambda small(q2, c);
    max_traces = 0;
    learn_chain(small, env, 5, rng, &max_traces);
    UNSIGNED_LONGS_EQUAL(40, max_traces);
    CHECK(small.stats().trace_evictions > 0);
}

TEST(SarsaLambda, rejects_bad_parameters) {
    const Problem p = chain::problem(3);
    WeightTable w(1 << 10);
    QFunction q(p, w);
    SarsaConfig c = SarsaConfig::from(p);
    c.gamma = 1.5;
    CHECK_THROWS(std::invalid_argument, SarsaLambda(q, c));
    c = SarsaConfig::from(p);
    c.epsilon = -0.1;
    CHECK_THROWS(std::invalid_argument, SarsaLambda(q, c));
}

TEST(SarsaLambda, allocates_nothing_per_step) {
    if (!rtdyna::rt::alloc_counting_active()) {
        UT_PRINT("allocation counting inactive in this build (sanitizer): nothing to check");
        return;
    }
    const Problem p = chain::problem(20);
    WeightTable w(1 << 16);
    QFunction q(p, w);
    SarsaLambda agent(q, SarsaConfig::from(p));
    chain::Env env(20);
    Rng rng(11);
    learn_chain(agent, env, 2, rng);  // warm up
    rtdyna::rt::AllocGuard guard;
    learn_chain(agent, env, 50, rng);
    TickInfo tick;
    run_episode(p, env, agent, {0.0}, true, rng, tick);
    UNSIGNED_LONGS_EQUAL(0, guard.allocs().allocations());
    UNSIGNED_LONGS_EQUAL(0, guard.allocs().frees);
    CHECK(agent.stats().control_steps > 1000);
}

TEST_GROUP(Experiment){};

TEST(Experiment, is_deterministic_for_a_seed_and_learns_the_chain) {
    const Problem p = chain::problem(5);
    chain::Env env(5);
    auto once = [&](uint64_t seed) {
        WeightTable w(1 << 14);
        QFunction q(p, w);
        SarsaLambda agent(q, SarsaConfig::from(p));
        ExperimentConfig cfg;
        cfg.max_time_s = 3000;
        cfg.seed = seed;
        return run_experiment(p, env, agent, cfg);
    };
    const RunResult a = once(run_seed(1, 0)), b = once(run_seed(1, 0));
    CHECK(a.curve.size() > 20);
    UNSIGNED_LONGS_EQUAL(a.curve.size(), b.curve.size());
    for (std::size_t i = 0; i < a.curve.size(); ++i) {
        DOUBLES_EQUAL(a.curve[i].sim_time_s, b.curve[i].sim_time_s, 0.0);
        DOUBLES_EQUAL(a.curve[i].test_return, b.curve[i].test_return, 0.0);
    }
    DOUBLES_EQUAL(-5.0, a.curve.back().test_return, 0.0);  // the optimal walk
    CHECK(a.sim_time_s >= 3000);
    // Test trials do not count as learning time: times strictly increase by a learning trial.
    for (std::size_t i = 1; i < a.curve.size(); ++i) CHECK(a.curve[i].sim_time_s > a.curve[i - 1].sim_time_s);
    CHECK(run_seed(1, 0) != run_seed(1, 1));
}

TEST(Experiment, draws_the_start_states_that_trial_starts_lists_learning_and_test_alternately) {
    const Problem p = chain::problem(8);
    const RandomStartChain env(8);
    WeightTable w(1 << 14);
    QFunction q(p, w);
    SarsaLambda agent(q, SarsaConfig::from(p));
    StartRecorder rec;
    agent.set_experience_sink(&rec);
    ExperimentConfig cfg;
    cfg.max_time_s = 400;
    cfg.seed = run_seed(3, 1);
    const RunResult r = run_experiment(p, env, agent, cfg);
    LONGS_EQUAL(2 * r.learning_trials, rec.starts.size());
    TrialStarts starts(env, cfg.seed);
    int distinct = 0;
    for (std::size_t i = 0; i < rec.starts.size(); ++i) {
        CHECK_EQUAL(i % 2 == 1, rec.starts[i].second);  // learning, then test
        DOUBLES_EQUAL(starts.next()[0], rec.starts[i].first, 0.0);
        if (i > 0 && rec.starts[i].first != rec.starts[i - 1].first) ++distinct;
    }
    CHECK(distinct > 5);  // the starts do vary, so the match is not trivial
}
