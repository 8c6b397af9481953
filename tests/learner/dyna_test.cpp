#include <algorithm>
#include <atomic>
#include <cmath>
#include <chrono>
#include <memory>
#include <thread>
#include <vector>

#include "learner/dyna.hpp"
#include "learner/dyna_agent.hpp"
#include "learner/dyna_planner.hpp"
#include "learner/experiment.hpp"
#include "learner/lwr_model.hpp"
#include "learner/q_function.hpp"
#include "learner/weight_table.hpp"
#include "model_fixtures.hpp"
#include "rt/alloc_guard.hpp"
#include "rt/rng.hpp"

#include <CppUTest/TestHarness.h>

using namespace rtdyna::learner;
using rtdyna::rt::Rng;

namespace {
// A double integrator: x' = x + dt v, v' = v + dt u; reward -x²; terminal when |x| > 0.9.
class Integrator final : public Environment {
public:
    StateVec start(Rng& rng) const noexcept override {
        StateVec s{};
        s[0] = rng.uniform(-0.3, 0.3);
        return s;
    }
    Step step(const StateVec& s, int a) const noexcept override {
        Step st;
        const double u = a - 1.0;
        st.s_next = s;
        st.s_next[0] = s[0] + 0.05 * s[1];
        st.s_next[1] = std::max(-1.0, std::min(1.0, s[1] + 0.05 * u));
        st.r = reward(s, a, st.s_next);
        st.terminal = terminal(st.s_next);
        return st;
    }
    double reward(const StateVec&, int, const StateVec& sn) const noexcept override { return -sn[0] * sn[0]; }
    bool terminal(const StateVec& sn) const noexcept override { return std::fabs(sn[0]) > 0.9; }
};

Problem integrator_problem() {
    Problem p = testing::synthetic_problem(2);
    p.control_step_s = 0.05;
    p.trial_s = 2.0;
    return p;
}

DynaConfig small_config() {
    DynaConfig c;
    c.lwr.capacity = 5000;
    return c;
}

// Fill a model from random-policy episodes of the integrator.
void fill(Model& m, int n, uint64_t seed) {
    Integrator env;
    Rng rng(seed);
    StateVec s = env.start(rng);
    m.add_start_state(s);
    for (int i = 0; i < n; ++i) {
        const int a = static_cast<int>(rng.below(3));
        const auto st = env.step(s, a);
        m.add(Transition{s, a, st.s_next, st.r, st.terminal});
        s = st.s_next;
        if (st.terminal || i % 40 == 39) {
            s = env.start(rng);
            m.add_start_state(s);
        }
    }
    m.publish();
}

// Push a start state and n random-policy transitions of the integrator into a running Dyna, as
// the control thread does, pausing 2 ms every pause_every steps (0: never).
void push_walk(Dyna& dyna, int n, uint64_t seed, int pause_every) {
    Integrator env;
    Rng rng(seed);
    StateVec s = env.start(rng);
    dyna.note_start_state(s);
    for (int i = 0; i < n; ++i) {
        const int a = static_cast<int>(rng.below(3));
        const auto st = env.step(s, a);
        CHECK(dyna.push_transition(Transition{s, a, st.s_next, st.r, st.terminal}));
        s = st.terminal ? env.start(rng) : st.s_next;
        if (pause_every > 0 && i % pause_every == 0) std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
}

// n transitions from states uniform in [-0.5, 0.5]² under random actions, s' = s unless
// `outcome(t, rng)` changes it (it may also set r and terminal); one start state; published.
template <class Outcome>
void fill_around_origin(Model& m, int n, uint64_t seed, const StateVec& start, Outcome outcome) {
    Rng rng(seed);
    for (int i = 0; i < n; ++i) {
        Transition t;
        t.s[0] = rng.uniform(-0.5, 0.5);
        t.s[1] = rng.uniform(-0.5, 0.5);
        t.a = static_cast<int>(rng.below(3));
        t.s_next = t.s;
        outcome(t, rng);
        m.add(t);
    }
    m.add_start_state(start);
    m.publish();
}
}  // namespace

TEST_GROUP(Dyna){};

TEST(Dyna, a_predicted_terminal_state_is_absorbing_and_ends_the_planning_episode) {
    const Problem p = integrator_problem();
    WeightTable table(1 << 14);
    table.fill(1.0f / kTilings);  // Q = 1 everywhere: a bootstrap would show
    auto model = make_lwr_model(p, LwrConfig{});
    // Every stored transition terminates with reward -1.
    fill_around_origin(*model, 200, 1, StateVec{0.1, 0.0}, [](Transition& t, Rng&) {
        t.r = -1.0;
        t.terminal = true;
    });
    DynaConfig cfg = small_config();
    cfg.readout = Readout::mean;
    cfg.alpha_scale = 1.0 / p.alpha;  // planning α = 1: Q(s, a) jumps to its target
    Planner pl(p, table, *model, cfg, nullptr, nullptr, 3);
    CHECK(pl.step());
    CHECK(!pl.in_episode());
    CHECK_EQUAL(1u, pl.counters().terminals.load());
    QFunction q(p, table);
    // The updated action's target is r = -1 (absorbing), not r + γ Q(s', a') = -1 + γ.
    double v[kMaxActions];
    q.values(StateVec{0.1, 0.0}, v);
    const double lowest = std::min(v[0], std::min(v[1], v[2]));
    DOUBLES_EQUAL(-1.0, lowest, 1e-5);
}

// One-step episodes (every prediction terminal with r = +1, α = 1) from one start state, Q = 0
// before: each action planned gets Q = 1 there, so the count of such actions shows whether the
// planner explored. A greedy planner keeps to the first action it drew.
TEST(Dyna, a_planner_explores_with_its_own_epsilon_when_given_one_and_with_the_agents_otherwise) {
    Problem p = integrator_problem();
    p.epsilon = 0.0;  // the agent's policy: greedy
    auto model = make_lwr_model(p, LwrConfig{});
    const StateVec start{0.1, 0.0};
    fill_around_origin(*model, 200, 1, start, [](Transition& t, Rng&) {
        t.r = 1.0;
        t.terminal = true;
    });
    const auto actions_planned = [&](double plan_epsilon) {
        WeightTable table(1 << 14);
        table.fill(0.0f);
        DynaConfig cfg = small_config();
        cfg.readout = Readout::mean;
        cfg.alpha_scale = 1.0 / p.alpha;
        cfg.epsilon = plan_epsilon;
        Planner pl(p, table, *model, cfg, nullptr, nullptr, 5);
        for (int i = 0; i < 60; ++i) CHECK(pl.step());
        QFunction q(p, table);
        double v[kMaxActions];
        q.values(start, v);
        int n = 0;
        for (int a = 0; a < p.action_count; ++a) n += std::fabs(v[a] - 1.0) < 1e-5;
        return n;
    };
    CHECK_EQUAL(1, actions_planned(-1.0));  // the agent's ε = 0
    CHECK_EQUAL(1, actions_planned(0.0));
    CHECK_EQUAL(3, actions_planned(1.0));
}

// Each one-step episode (every prediction terminal, α = 1) writes -1 into Q at the state it began
// in, so Q shows which start states were planned from.
TEST(Dyna, planning_from_the_task_start_distribution_draws_fresh_starts_instead_of_experienced_ones) {
    const Problem p = integrator_problem();
    const StateVec experienced{0.8, 0.8};  // far from the task's starts (|x| <= 0.3, v = 0) in tiles
    auto model = make_lwr_model(p, LwrConfig{});
    fill_around_origin(*model, 200, 1, experienced, [](Transition& t, Rng&) {
        t.r = -1.0;
        t.terminal = true;
    });
    Integrator env;
    for (PlanStart start : {PlanStart::experienced_start, PlanStart::task_start}) {
        WeightTable table(1 << 20);  // large enough that no two of the few tiles touched share a weight
        table.fill(1.0f / kTilings);
        DynaConfig cfg = small_config();
        cfg.readout = Readout::mean;
        cfg.alpha_scale = 1.0 / p.alpha;
        cfg.start = start;
        Planner pl(p, table, *model, cfg, &env, nullptr, 3);
        for (int i = 0; i < 50; ++i) CHECK(pl.step());
        CHECK_EQUAL(50u, pl.counters().episodes.load());
        QFunction q(p, table);
        double at_experienced[kMaxActions], at_first_draw[kMaxActions];
        q.values(experienced, at_experienced);
        Rng planner_rng(3);  // the planner's first draw is the task's first start from its seed
        q.values(env.start(planner_rng), at_first_draw);
        const bool task = start == PlanStart::task_start;
        DOUBLES_EQUAL(task ? 1.0 : -1.0, *std::min_element(at_experienced, at_experienced + 3), 1e-5);
        // Overlapping draws share tiles, so there Q falls below -1; untouched it stays 1.
        const double first_draw_lowest = *std::min_element(at_first_draw, at_first_draw + 3);
        if (task) CHECK(first_draw_lowest < -0.99);
        else DOUBLES_EQUAL(1.0, first_draw_lowest, 1e-5);
    }
}

// One absorbing update with α = 1 writes its reward into Q(s, a), so the planner's reward shows.
TEST(Dyna, the_mean_reward_option_plans_on_the_learned_mean_plus_its_sd_bonus_and_scale_and_offset_apply) {
    const Problem p = integrator_problem();
    auto model = make_lwr_model(p, LwrConfig{});
    // Every transition terminates; its reward is -1 with noise of sd 1, so the fit's σ is about 1.
    fill_around_origin(*model, 400, 5, StateVec{0.1, 0.0}, [](Transition& t, Rng& rng) {
        t.r = -1.0 + rng.normal();
        t.terminal = true;
    });
    auto planned_reward = [&](bool mean_reward, double scale = 1.0, double offset = 0.0, double sd_bonus = 0.0) {
        WeightTable table(1 << 14);
        DynaConfig cfg = small_config();
        cfg.mean_reward = mean_reward;
        cfg.reward_sd_bonus = sd_bonus;
        cfg.reward_scale = scale;
        cfg.reward_offset = offset;
        cfg.alpha_scale = 1.0 / p.alpha;
        Planner pl(p, table, *model, cfg, nullptr, nullptr, 6);
        CHECK(pl.step());
        CHECK_EQUAL(1u, pl.counters().terminals.load());
        double v[kMaxActions];
        QFunction(p, table).values(StateVec{0.1, 0.0}, v);
        // The one updated action: the rest are still 0.
        return *std::max_element(v, v + p.action_count,
                                 [](double x, double y) { return std::fabs(x) < std::fabs(y); });
    };
    // The learned mean at the start state, for each action: the planner's one update is one of these.
    auto reader = model->make_reader();
    reader->refresh();
    Rng rng(1);
    double means[kMaxActions], sds[kMaxActions];
    for (int a = 0; a < p.action_count; ++a) {
        Prediction pr;
        CHECK(reader->predict(StateVec{0.1, 0.0}, a, Readout::mean, rng, pr) == PredictStatus::ok);
        means[a] = pr.r;
        sds[a] = pr.r_sd;
        DOUBLES_EQUAL(-1.0, pr.r, 0.4);
        CHECK(pr.r_sd > 0.1);  // a fit to noise of sd 1 over 12 neighbours: something to draw
    }
    auto distance_to_a_mean = [&](double r, double bonus = 0.0) {
        double d = 1e9;
        for (int a = 0; a < p.action_count; ++a) d = std::min(d, std::fabs(r - (means[a] + bonus * sds[a])));
        return d;
    };
    CHECK(distance_to_a_mean(planned_reward(true)) < 1e-5);
    CHECK(distance_to_a_mean(planned_reward(false)) > 0.01);  // a draw of sd about 1
    CHECK(distance_to_a_mean((planned_reward(true, 0.5, 0.25) - 0.25) / 0.5) < 1e-5);
    const double optimistic = planned_reward(true, 1.0, 0.0, 2.0);
    CHECK(distance_to_a_mean(optimistic, 2.0) < 1e-5);
    CHECK(distance_to_a_mean(optimistic) > 0.1);  // two sds above the mean
}

TEST(Dyna, an_unreliable_prediction_ends_the_planning_episode_without_an_update) {
    const Problem p = integrator_problem();
    WeightTable table(1 << 14);
    auto model = make_lwr_model(p, LwrConfig{});
    // Next states scattered far beyond the state range: σ > range.
    fill_around_origin(*model, 500, 2, StateVec{0.0, 0.0},
                       [](Transition& t, Rng& rng) { t.s_next[0] += 20.0 * rng.normal(); });
    Planner pl(p, table, *model, small_config(), nullptr, nullptr, 4);
    CHECK(!pl.step());
    CHECK(!pl.in_episode());
    CHECK_EQUAL(1u, pl.counters().unreliable.load());
    CHECK_EQUAL(0u, pl.counters().updates.load());
}

namespace {
// The reward is the next state's second coordinate and every state is terminal, so that one
// planning update with α = 1 writes that coordinate, as the planner saw it, into Q(s, a).
class ReportsVelocity final : public Environment {
public:
    StateVec start(Rng&) const noexcept override { return StateVec{}; }
    Step step(const StateVec& s, int) const noexcept override { return Step{s, 0.0, true}; }
    double reward(const StateVec&, int, const StateVec& sn) const noexcept override { return sn[1]; }
    bool terminal(const StateVec&) const noexcept override { return true; }
};
}  // namespace

TEST(Dyna, a_planning_episode_is_cut_at_the_trial_length_or_at_the_configured_step_count) {
    const Problem p = integrator_problem();  // 2 s trials of 50 ms: 40 steps
    auto model = make_lwr_model(p, LwrConfig{});
    // s' = s, reward 0, never terminal: every prediction is reliable, so only the cap ends one.
    fill_around_origin(*model, 300, 7, StateVec{0.0, 0.0}, [](Transition&, Rng&) {});
    for (int cap : {0, 7, 100}) {
        WeightTable table(1 << 14);
        DynaConfig cfg = small_config();
        cfg.readout = Readout::mean;
        cfg.episode_steps = cap;
        Planner pl(p, table, *model, cfg, nullptr, nullptr, 8);
        const int expected = cap == 0 ? 40 : cap;
        for (int i = 1; i < expected; ++i) CHECK(pl.step() && pl.in_episode());
        CHECK(pl.step());
        CHECK(!pl.in_episode());
        CHECK_EQUAL(1u, pl.counters().timeouts.load());
        CHECK_EQUAL(static_cast<uint64_t>(expected), pl.counters().updates.load());
    }
}

TEST(Dyna, a_prediction_beyond_a_state_range_is_counted_and_planned_from_as_predicted) {
    // Every stored transition adds 3 to s[1], whose range is [-1, 1].
    const Problem p = integrator_problem();
    WeightTable table(1 << 14);
    auto model = make_lwr_model(p, LwrConfig{});
    fill_around_origin(*model, 300, 5, StateVec{0.0, 0.0}, [](Transition& t, Rng&) { t.s_next[1] += 3.0; });
    ReportsVelocity env;
    DynaConfig cfg = small_config();
    cfg.readout = Readout::mean;
    cfg.known_reward = true;
    cfg.alpha_scale = 1.0 / p.alpha;
    Planner pl(p, table, *model, cfg, &env, nullptr, 6);
    CHECK(pl.step());
    CHECK_EQUAL(1u, pl.counters().out_of_range.load());
    CHECK_EQUAL(1u, pl.counters().updates.load());
    double v[kMaxActions];
    QFunction(p, table).values(StateVec{0.0, 0.0}, v);
    DOUBLES_EQUAL(3.0, std::max(v[0], std::max(v[1], v[2])), 1e-3);  // Q = s'[1], not clamped to 1
}

TEST(Dyna, a_planner_draws_from_the_model_nothing_that_the_known_reward_or_the_mean_reward_replaces) {
    const Problem p = integrator_problem();
    WeightTable table(1 << 14);
    auto model = make_lwr_model(p, LwrConfig{});
    fill(*model, 400, 3);
    Integrator env;
    const auto readout_of = [&](Readout configured, bool known, bool mean_reward = false) {
        DynaConfig cfg = small_config();
        cfg.readout = configured;
        cfg.known_reward = known;
        cfg.mean_reward = mean_reward;
        return Planner(p, table, *model, cfg, &env, nullptr, 1).readout();
    };
    // The task's reward and termination replace the model's, so they are not drawn.
    CHECK(readout_of(Readout::stochastic, true) == Readout::drawn_state);
    CHECK(readout_of(Readout::mean_state, true) == Readout::mean);
    CHECK(readout_of(Readout::mean_drawn_termination, true) == Readout::mean);
    CHECK(readout_of(Readout::mean, true) == Readout::mean);
    // The learned reward keeps the readout asked for.
    CHECK(readout_of(Readout::stochastic, false) == Readout::stochastic);
    CHECK(readout_of(Readout::mean_drawn_termination, false) == Readout::mean_drawn_termination);
    // The mean reward replaces the drawn reward alone.
    CHECK(readout_of(Readout::stochastic, false, true) == Readout::mean_reward);
    CHECK(readout_of(Readout::mean_state, false, true) == Readout::mean_drawn_termination);
    CHECK(readout_of(Readout::mean_drawn_termination, false, true) == Readout::mean_drawn_termination);
    CHECK(readout_of(Readout::mean, false, true) == Readout::mean);
}

TEST(Dyna, a_prediction_beyond_a_state_range_ends_the_episode_or_is_terminal_when_asked) {
    // Every stored transition adds 3 to s[1] (range [-1, 1]) and earns 2; none terminates.
    const Problem p = integrator_problem();
    auto model = make_lwr_model(p, LwrConfig{});
    fill_around_origin(*model, 300, 5, StateVec{0.0, 0.0}, [](Transition& t, Rng&) {
        t.s_next[1] += 3.0;
        t.r = 2.0;
    });
    for (OutOfRange o : {OutOfRange::plan_on, OutOfRange::end_episode, OutOfRange::terminal}) {
        WeightTable table(1 << 14);
        table.fill(1.0f / kTilings);  // Q = 1 everywhere: a bootstrap would show
        DynaConfig cfg = small_config();
        cfg.readout = Readout::mean;
        cfg.alpha_scale = 1.0 / p.alpha;
        cfg.out_of_range = o;
        Planner pl(p, table, *model, cfg, nullptr, nullptr, 6);
        const bool updated = pl.step();
        CHECK_EQUAL(1u, pl.counters().out_of_range.load());
        double v[kMaxActions];
        QFunction(p, table).values(StateVec{0.0, 0.0}, v);
        const double highest = std::max(v[0], std::max(v[1], v[2]));
        if (o == OutOfRange::end_episode) {  // dropped: no update, the episode is over
            CHECK(!updated);
            CHECK(!pl.in_episode());
            CHECK_EQUAL(0u, pl.counters().updates.load());
            DOUBLES_EQUAL(1.0, highest, 1e-5);
        } else if (o == OutOfRange::terminal) {  // absorbing: target r = 2, no bootstrap
            CHECK(updated);
            CHECK(!pl.in_episode());
            CHECK_EQUAL(1u, pl.counters().terminals.load());
            DOUBLES_EQUAL(2.0, highest, 1e-3);
        } else {  // planned on: target r + γ Q(s', a') = 2 + γ
            CHECK(updated);
            CHECK(pl.in_episode());
            DOUBLES_EQUAL(2.0 + p.gamma, highest, 1e-3);
        }
    }
}

TEST(Dyna, a_planning_step_allocates_nothing) {
    if (!rtdyna::rt::alloc_counting_active()) return;  // sanitizer build: no counting interposer
    const Problem p = integrator_problem();
    WeightTable table(1 << 14);
    auto model = make_lwr_model(p, LwrConfig{});
    fill(*model, 3000, 5);
    Planner pl(p, table, *model, small_config(), nullptr, nullptr, 6);
    for (int i = 0; i < 100; ++i) pl.step();
    rtdyna::rt::AllocGuard guard;
    int updates = 0;
    for (int i = 0; i < 5000; ++i) updates += pl.step();
    CHECK_EQUAL(0u, guard.allocs().allocations());
    CHECK_EQUAL(0u, guard.allocs().frees);
    CHECK(updates > 4000);
}

TEST(Dyna, planners_never_read_a_freed_tree_while_the_model_is_rebuilt_under_them) {
    // Run under SAN=thread: two planners predict while the writer appends and republishes.
    const Problem p = integrator_problem();
    LwrConfig cfg;
    cfg.capacity = 20000;
    LwrModel<2, 1> model(p, cfg);
    fill(model, 200, 7);
    std::atomic<bool> stop{false};
    std::atomic<uint64_t> ok_predictions{0};
    auto reader_loop = [&](uint64_t seed) {
        auto rd = model.make_reader();
        Rng rng(seed);
        uint64_t ok = 0;
        while (!stop.load(std::memory_order_relaxed)) {
            rd->refresh();
            StateVec s{};
            s[0] = rng.uniform(-0.5, 0.5);
            Prediction pr;
            if (rd->predict(s, static_cast<int>(rng.below(3)), Readout::stochastic, rng, pr) == PredictStatus::ok) {
                ++ok;
                CHECK(std::isfinite(pr.s_next[0]));
            }
            StateVec st;
            if (rd->random_state(rng, st)) CHECK(std::isfinite(st[0]));
        }
        ok_predictions.fetch_add(ok);
    };
    std::thread a(reader_loop, 11), b(reader_loop, 12);
    Integrator env;
    Rng rng(13);
    StateVec s = env.start(rng);
    std::size_t max_live = 0;
    for (int round = 0; round < 150; ++round) {
        for (int i = 0; i < 20; ++i) {
            const int act = static_cast<int>(rng.below(3));
            const auto st = env.step(s, act);
            model.add(Transition{s, act, st.s_next, st.r, st.terminal});
            s = st.terminal ? env.start(rng) : st.s_next;
        }
        model.publish();
        max_live = std::max(max_live, model.live_snapshots());
    }
    stop = true;
    a.join();
    b.join();
    CHECK_EQUAL(151u, model.rebuilds());
    CHECK(ok_predictions.load() > 100);
    CHECK(max_live <= 3);  // P + 1 trees at most
}

TEST(Dyna, free_running_planners_learn_from_pushed_transitions_and_stop_cleanly) {
    const Problem p = integrator_problem();
    WeightTable table(1 << 14);
    DynaConfig cfg = small_config();
    cfg.planners = 2;
    Dyna dyna(p, table, cfg);
    dyna.start();
    push_walk(dyna, 400, 21, 50);
    // Give the model thread and the planners a moment.
    for (int i = 0; i < 200 && (dyna.stats().model_published < 400 || dyna.stats().planning_updates < 1000); ++i)
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
    dyna.stop();
    const DynaStats st = dyna.stats();
    CHECK_EQUAL(400u, st.model_size);
    CHECK_EQUAL(400u, st.model_published);
    CHECK(st.rebuilds >= 2);
    CHECK(st.planning_updates >= 1000);
    CHECK(st.planning_cpu_s > 0);  // each planner thread adds its CPU time on its way out
}

namespace {
// Rebuilds made while rows 200..400 arrive, one transition per control step of 0.05 s (lockstep
// timing: the rebuild schedule runs in control_step).
uint64_t rebuilds_over_200_rows(double rebuild_every_s) {
    const Problem p = integrator_problem();
    WeightTable table(1 << 14);
    DynaConfig cfg = small_config();
    cfg.timing = PlanTiming::lockstep;
    cfg.rebuild_every_s = rebuild_every_s;
    Dyna dyna(p, table, cfg);
    Integrator env;
    Rng rng(5);
    StateVec s = env.start(rng);
    uint64_t at_200 = 0;
    for (int i = 0; i < 400; ++i) {
        const int a = static_cast<int>(rng.below(3));
        const auto st = env.step(s, a);
        CHECK(dyna.push_transition(Transition{s, a, st.s_next, st.r, st.terminal}));
        s = st.terminal ? env.start(rng) : st.s_next;
        dyna.control_step(0);
        if (i == 199) at_200 = dyna.stats().rebuilds;
    }
    CHECK_EQUAL(400u, dyna.stats().model_size);
    return dyna.stats().rebuilds - at_200;
}
}  // namespace

TEST(Dyna, the_model_is_rebuilt_after_each_period_of_new_experience_once_it_has_grown) {
    // 1 s is 20 control steps: 200 new rows, 10 rebuilds. At 200 rows and more, a quarter more
    // rows (the small model's rule) takes longer than that.
    CHECK_EQUAL(10u, rebuilds_over_200_rows(1.0));
    CHECK_EQUAL(200u, rebuilds_over_200_rows(0.05));  // every control step
    CHECK_EQUAL(200u, rebuilds_over_200_rows(0.01));  // no more often than rows arrive
}

TEST(Dyna, transitions_pushed_just_before_stop_still_reach_the_store) {
    // rtdyna joins its control loop, stops DYNA, then checkpoints the store: nothing the control
    // thread pushed may be left in the ring (the model thread polls every 2 ms).
    const Problem p = integrator_problem();
    WeightTable table(1 << 14);
    DynaConfig cfg = small_config();
    cfg.planners = 1;
    Dyna dyna(p, table, cfg);
    dyna.start();
    push_walk(dyna, 1000, 5, 0);
    dyna.stop();
    CHECK_EQUAL(1000u, dyna.stats().model_size);
}

TEST(Dyna, planner_random_streams_are_saved_while_they_run_and_restored_into_new_planners) {
    const Problem p = integrator_problem();
    WeightTable table(1 << 14);
    DynaConfig cfg = small_config();
    cfg.planners = 2;
    Dyna dyna(p, table, cfg);
    fill(dyna.model(), 300, 4);
    const auto before = dyna.planner_rng_states();
    LONGS_EQUAL(2, before.size());
    dyna.start();
    for (int i = 0; i < 200 && dyna.stats().planning_updates < 2000; ++i)
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
    const auto running = dyna.planner_rng_states();  // read while the planners run
    dyna.stop();
    const auto same = [](const rtdyna::rt::Rng::State& a, const rtdyna::rt::Rng::State& b) {
        return std::equal(std::begin(a.s), std::end(a.s), std::begin(b.s));
    };
    CHECK(!same(before[0], running[0]));  // they moved on
    CHECK(!same(running[0], running[1]));  // and are two streams
    cfg.seed = 99;
    Dyna resumed(p, table, cfg);
    CHECK(!same(resumed.planner_rng_states()[0], running[0]));
    CHECK_FALSE(resumed.set_planner_rng_states({running[0]}));  // one state for two planners
    CHECK(resumed.set_planner_rng_states(running));
    const auto now = resumed.planner_rng_states();
    CHECK(same(now[0], running[0]) && same(now[1], running[1]));
}

namespace {
std::vector<CurvePoint> lockstep_run(uint64_t seed, PlanTiming timing, int planners = 1, uint64_t* steps = nullptr,
                                     uint64_t* ticks = nullptr, double* planning_cpu_s = nullptr) {
    const Problem p = integrator_problem();
    Integrator env;
    WeightTable table(1 << 14);
    QFunction q(p, table);
    DynaConfig cfg = small_config();
    cfg.timing = timing;
    cfg.planners = timing == PlanTiming::lockstep ? planners : 0;
    cfg.seed = seed;
    DynaAgent agent(q, SarsaConfig::from(p), cfg, 30, &env);
    ExperimentConfig ex;
    ex.max_time_s = 12.0;
    ex.seed = seed;
    const RunResult r = run_experiment(p, env, agent, ex);
    CHECK(r.stats.planning_updates > 1000);
    if (steps) *steps = agent.dyna().stats().planning_steps;
    if (ticks) *ticks = r.stats.control_steps;
    if (planning_cpu_s) *planning_cpu_s = agent.dyna().stats().planning_cpu_s;
    return r.curve;
}

bool same(const std::vector<CurvePoint>& a, const std::vector<CurvePoint>& b) {
    if (a.size() != b.size()) return false;
    for (std::size_t i = 0; i < a.size(); ++i)
        if (a[i].sim_time_s != b[i].sim_time_s || a[i].test_return != b[i].test_return) return false;
    return true;
}
}  // namespace

TEST(Dyna, lockstep_with_one_planner_and_a_fixed_seed_gives_identical_curves) {
    const auto a = lockstep_run(5, PlanTiming::lockstep);
    const auto b = lockstep_run(5, PlanTiming::lockstep);
    const auto c = lockstep_run(6, PlanTiming::lockstep);
    CHECK(a.size() > 3);
    CHECK(same(a, b));
    CHECK(!same(a, c));
}

TEST(Dyna, single_threaded_dyna_plans_inline_and_matches_lockstep_with_one_planner) {
    const auto a = lockstep_run(7, PlanTiming::inline_);
    const auto b = lockstep_run(7, PlanTiming::inline_);
    CHECK(same(a, b));
    CHECK(same(a, lockstep_run(7, PlanTiming::lockstep)));
}

TEST(Dyna, lockstep_with_two_planner_threads_makes_exactly_k_steps_per_control_step) {
    uint64_t steps = 0, ticks = 0;
    lockstep_run(8, PlanTiming::lockstep, 2, &steps, &ticks);
    CHECK(ticks > 100);
    // K = 30 per learning control step; test trials (no planning) are about half of the steps.
    CHECK(steps > 0);
    CHECK_EQUAL(0u, steps % 30);
    CHECK(steps <= 30 * ticks);
}

namespace {
// Forwards to a DynaAgent and counts the ticks, the episodes and the real steps of learning and
// of test trials.
class TickCounter final : public Agent {
public:
    explicit TickCounter(DynaAgent& a) : a_(a) {}
    const char* name() const noexcept override { return a_.name(); }
    void start() override { a_.start(); }
    void stop() noexcept override { a_.stop(); }
    int begin_episode(const StateVec& s0, bool test, Rng& rng) noexcept override {
        test_ = test;
        ++(test ? test_episodes : learning_episodes);
        return a_.begin_episode(s0, test, rng);
    }
    int step(double r, const StateVec& s, bool t, Rng& rng) noexcept override {
        ++(test_ ? test_steps : learning_steps);
        return a_.step(r, s, t, rng);
    }
    void end_episode(bool timeout) noexcept override { a_.end_episode(timeout); }
    void tick(const TickInfo& info) noexcept override {
        ++(info.test_trial ? test_ticks : learning_ticks);
        a_.tick(info);
    }
    AgentStats stats() const noexcept override { return a_.stats(); }
    uint64_t learning_ticks = 0, test_ticks = 0;
    uint64_t learning_steps = 0, test_steps = 0;
    uint64_t learning_episodes = 0, test_episodes = 0;

private:
    DynaAgent& a_;
    bool test_ = false;
};

// A 6 s lockstep run on the integrator: the planners' counts, what the agent reports to the
// runner, and the ticks, episodes and real steps of learning and of test trials.
struct IntegratorRun {
    DynaStats dyna;
    AgentStats agent;
    uint64_t learning_ticks = 0, test_ticks = 0;
    uint64_t learning_steps = 0, test_steps = 0;
    uint64_t learning_episodes = 0, test_episodes = 0;
};

IntegratorRun run_integrator(bool plan_in_tests, TestTrialData test_data = TestTrialData::none,
                             bool learning_transitions = true) {
    const Problem p = integrator_problem();
    Integrator env;
    WeightTable table(1 << 14);
    QFunction q(p, table);
    DynaConfig cfg = small_config();
    cfg.timing = PlanTiming::lockstep;
    cfg.plan_in_test_trials = plan_in_tests;
    cfg.test_trial_data = test_data;
    cfg.learning_trial_transitions = learning_transitions;
    DynaAgent agent(q, SarsaConfig::from(p), cfg, 30, &env);
    TickCounter counter(agent);
    ExperimentConfig ex;
    ex.max_time_s = 6.0;
    const RunResult r = run_experiment(p, env, counter, ex);
    return {agent.dyna().stats(),   r.stats,           counter.learning_ticks,    counter.test_ticks,
            counter.learning_steps, counter.test_steps, counter.learning_episodes, counter.test_episodes};
}
}  // namespace

TEST(Dyna, planners_plan_during_test_trials_only_when_asked_to) {
    const IntegratorRun paused = run_integrator(false);
    CHECK(paused.test_ticks > 50);
    CHECK_EQUAL(30 * paused.learning_ticks, paused.dyna.planning_steps);
    const IntegratorRun planning = run_integrator(true);
    CHECK(planning.test_ticks > 50);
    CHECK_EQUAL(30 * (planning.learning_ticks + planning.test_ticks), planning.dyna.planning_steps);
}

TEST(Dyna, test_trials_feed_the_model_only_what_they_are_asked_to) {
    const IntegratorRun none = run_integrator(false);
    CHECK(none.test_episodes >= 3);
    CHECK(none.test_steps > 50);
    CHECK_EQUAL(0u, none.dyna.ring_drops + none.dyna.store_drops);
    CHECK_EQUAL(none.learning_steps, none.dyna.model_size);
    CHECK_EQUAL(none.learning_episodes, none.dyna.start_states);
    // The ring is drained at learning steps only (the planners are paused in test trials), so
    // the last test trial's start state and transitions are still in it when the run ends.
    const IntegratorRun starts = run_integrator(false, TestTrialData::start_states);
    CHECK_EQUAL(0u, starts.dyna.ring_drops + starts.dyna.store_drops);
    CHECK_EQUAL(starts.learning_steps, starts.dyna.model_size);
    CHECK_EQUAL(starts.learning_episodes + starts.test_episodes - 1, starts.dyna.start_states);
    const IntegratorRun all = run_integrator(false, TestTrialData::all);
    CHECK_EQUAL(0u, all.dyna.ring_drops + all.dyna.store_drops);
    CHECK(all.dyna.model_size > all.learning_steps + all.test_steps / 2);
    CHECK(all.dyna.model_size <= all.learning_steps + all.test_steps);
    CHECK_EQUAL(all.learning_episodes + all.test_episodes - 1, all.dyna.start_states);
    // The diagnostic without the learning trials' transitions: the test trials' alone, and still
    // every start state. The upper bound would fail with the learning steps in.
    const IntegratorRun tests_only = run_integrator(false, TestTrialData::all, false);
    CHECK_EQUAL(0u, tests_only.dyna.ring_drops + tests_only.dyna.store_drops);
    CHECK(tests_only.learning_steps > tests_only.test_steps / 2);
    CHECK(tests_only.dyna.model_size > tests_only.test_steps / 2);
    CHECK(tests_only.dyna.model_size <= tests_only.test_steps);
    CHECK_EQUAL(tests_only.learning_episodes + tests_only.test_episodes - 1, tests_only.dyna.start_states);
}

TEST(Dyna, the_agent_reports_how_its_planning_episodes_ended) {
    const IntegratorRun run = run_integrator(false);
    const DynaStats& d = run.dyna;
    // Each cause's counting is tested above; here, that the agent passes every count on.
    CHECK(d.episodes > 10);
    CHECK(d.timeouts > 0);
    CHECK(d.terminals + d.timeouts + d.unreliable <= d.episodes);
    const struct {
        const char* name;
        uint64_t value;
    } ends[] = {{"planning_episodes", d.episodes},
                {"terminal_episodes", d.terminals},
                {"timeout_episodes", d.timeouts},
                {"unreliable_episodes", d.unreliable},
                {"failed_predictions", d.failed}};
    for (const auto& e : ends) {
        const AgentStats::Extra* x = run.agent.find_extra(e.name);
        CHECK_TEXT(x != nullptr, e.name);
        if (x) DOUBLES_EQUAL(static_cast<double>(e.value), x->value, 0);
    }
}

TEST(Dyna, planning_cpu_time_is_counted_in_every_timing_and_reported_per_second_planned_in) {
    // Lockstep with one planner (on the agent's thread) and inline: around the planning loop.
    for (bool plan_in_tests : {false, true}) {
        const IntegratorRun run = run_integrator(plan_in_tests);
        CHECK(run.dyna.planning_cpu_s > 0);
        const AgentStats::Extra* x = run.agent.find_extra("planning_cpu_per_s");
        CHECK(x != nullptr);
        // Per second of control time in which the planners were on: test trials count only
        // when they plan too.
        const uint64_t planned = run.learning_ticks + (plan_in_tests ? run.test_ticks : 0);
        const double planned_s = static_cast<double>(planned) * integrator_problem().control_step_s;
        if (x) DOUBLES_EQUAL(run.dyna.planning_cpu_s / planned_s, x->value, 1e-12);
    }
    double inline_cpu = 0, threads_cpu = 0;
    lockstep_run(9, PlanTiming::inline_, 1, nullptr, nullptr, &inline_cpu);
    lockstep_run(9, PlanTiming::lockstep, 2, nullptr, nullptr, &threads_cpu);  // two planner threads
    CHECK(inline_cpu > 0);
    CHECK(threads_cpu > 0);
}

TEST(Dyna, bad_configurations_are_refused_with_a_named_reason) {
    const Problem p = integrator_problem();
    DynaConfig cfg;
    cfg.perfect_model = true;
    STRCMP_CONTAINS("need the task's environment", validate(cfg, p, nullptr).c_str());
    cfg.perfect_model = false;
    cfg.planners = 1000;
    STRCMP_CONTAINS("planners must be", validate(cfg, p, nullptr).c_str());
    cfg.planners = 1;
    cfg.timing = PlanTiming::inline_;
    STRCMP_CONTAINS("inline", validate(cfg, p, nullptr).c_str());
    cfg.timing = PlanTiming::free;
    cfg.episode_steps = -1;
    STRCMP_CONTAINS("episode steps", validate(cfg, p, nullptr).c_str());
    cfg.episode_steps = 0;
    CHECK(validate(cfg, p, nullptr).empty());
    cfg.learning_trial_transitions = false;
    STRCMP_CONTAINS("learns only from test trials' (test trial data must be all)", validate(cfg, p, nullptr).c_str());
    cfg.test_trial_data = TestTrialData::all;
    CHECK(validate(cfg, p, nullptr).empty());
    cfg.learning_trial_transitions = true;
    cfg.start = PlanStart::task_start;
    STRCMP_CONTAINS("start distribution needs the task's environment", validate(cfg, p, nullptr).c_str());
    cfg.start = PlanStart::experienced_start;
    Integrator env;
    cfg.mean_reward = true;
    cfg.known_reward = true;
    STRCMP_CONTAINS("needs a learned reward", validate(cfg, p, &env).c_str());
    cfg.known_reward = false;
    CHECK(validate(cfg, p, &env).empty());
    cfg.reward_offset = NAN;
    STRCMP_CONTAINS("reward scale and offset", validate(cfg, p, &env).c_str());
    cfg.reward_offset = 0;
    cfg.mean_reward = false;
    cfg.reward_sd_bonus = 1.0;
    STRCMP_CONTAINS("needs the mean reward", validate(cfg, p, &env).c_str());
    cfg.mean_reward = true;
    CHECK(validate(cfg, p, &env).empty());
    cfg.reward_sd_bonus = INFINITY;
    STRCMP_CONTAINS("sd bonus must be finite", validate(cfg, p, &env).c_str());
}
