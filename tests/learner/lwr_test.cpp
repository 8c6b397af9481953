#include <algorithm>
#include <cmath>
#include <vector>
#include <memory>
#include <string>

#include "learner/lwr.hpp"
#include "learner/lwr_model.hpp"
#include "model_fixtures.hpp"
#include "rt/alloc_guard.hpp"
#include "rt/rng.hpp"

#include <CppUTest/TestHarness.h>

using namespace rtdyna::learner;
using rtdyna::rt::Rng;

namespace {
// A linear system: s' = s + L [s, a] + c, r = linear, never terminal.
Transition linear_step(const StateVec& s, int a, double noise, Rng& rng) {
    const double u = a - 1.0;
    Transition t;
    t.s = s;
    t.a = a;
    t.s_next[0] = s[0] + 0.1 * s[0] - 0.2 * s[1] + 0.05 * u + 0.01 + noise * rng.normal();
    t.s_next[1] = s[1] + 0.3 * s[0] + 0.02 * u - 0.03 + noise * rng.normal();
    t.r = -s[0] + 2 * s[1] + 0.5 * u + noise * rng.normal();
    t.terminal = false;
    return t;
}

// A query inside the data's [-1, 1]², away from its edges (s[0] drawn first, then s[1]).
StateVec inner_query(Rng& rng) {
    StateVec s{};
    s[0] = rng.uniform(-0.8, 0.8);
    s[1] = rng.uniform(-0.8, 0.8);
    return s;
}

std::unique_ptr<Model> filled_model(int n, double noise, float eps, uint64_t seed,
                                    LwrConfig::RewardFit fit = LwrConfig::RewardFit::linear) {
    LwrConfig cfg;
    cfg.capacity = 20000;
    cfg.eps = eps;
    cfg.reward_fit = fit;
    auto m = make_lwr_model(testing::synthetic_problem(2), cfg);
    Rng rng(seed);
    for (int i = 0; i < n; ++i) {
        StateVec s{};
        s[0] = rng.uniform(-1, 1);
        s[1] = rng.uniform(-1, 1);
        m->add(linear_step(s, static_cast<int>(rng.below(3)), noise, rng));
    }
    m->publish();
    return m;
}
}  // namespace

TEST_GROUP(Lwr){};

TEST(Lwr, the_neighbour_weights_exp_agrees_with_std_exp_over_its_whole_range) {
    using L = Lwr<4, 2>;
    double worst = 0.0;
    for (int i = 0; i <= 4000; i += 4) {
        L::V4 x, y;
        for (int l = 0; l < 4; ++l) x[l] = -(i + l) / 4003.0;
        L::exp_unit(x, y);
        for (int l = 0; l < 4; ++l) worst = std::max(worst, std::fabs(y[l] / std::exp(x[l]) - 1.0));
    }
    L::V4 ends = {0.0, -1.0, -0.5, -1e-300}, e;
    L::exp_unit(ends, e);
    DOUBLES_EQUAL(1.0, e[0], 0.0);
    DOUBLES_EQUAL(std::exp(-1.0), e[1], 1e-15);
    DOUBLES_EQUAL(1.0, e[3], 0.0);
    CHECK_TRUE(worst < 1e-14);
}

TEST(Lwr, reproduces_a_linear_system_exactly_up_to_the_ridge) {
    auto m = filled_model(2000, 0.0, 0.0f, 1);
    auto rd = m->make_reader();
    rd->refresh();
    Rng rng(2), dummy(3);
    for (int t = 0; t < 100; ++t) {
        StateVec s{};
        s[0] = rng.uniform(-0.9, 0.9);
        s[1] = rng.uniform(-0.9, 0.9);
        const int a = static_cast<int>(rng.below(3));
        Prediction p;
        CHECK(rd->predict(s, a, Readout::mean, rng, p) == PredictStatus::ok);
        const Transition truth = linear_step(s, a, 0.0, dummy);
        DOUBLES_EQUAL(truth.s_next[0], p.s_next[0], 1e-5);
        DOUBLES_EQUAL(truth.s_next[1], p.s_next[1], 1e-5);
        DOUBLES_EQUAL(truth.r, p.r, 1e-5);
        CHECK(!p.terminal);
        CHECK(p.s_sd[0] < 1e-4);
    }
}

namespace {
// Lwr<S, A>::fit on a linear system of S states and A action dimensions (every output a different
// linear function of every input): the mean of each output at the query must be that function's
// value. It reads each neighbour's row four neighbours at a time through transposes
// (lwr.hpp), so an input or output in the wrong lane or column would show here.
template <int S, int A>
void check_linear_fit_in_dimensions() {
    using L = Lwr<S, A>;
    Problem p = testing::synthetic_problem(S);
    p.action_dim = A;
    p.action_count = A == 1 ? 3 : 9;
    for (int a = 0; a < p.action_count; ++a)
        p.actions[std::size_t(a)] = A == 1 ? ActionVec{a - 1.0, 0.0} : ActionVec{a % 3 - 1.0, a / 3 - 1.0};
    p.action_lo = {-1.0, A == 1 ? 0.0 : -1.0};
    p.action_hi = {1.0, A == 1 ? 0.0 : 1.0};
    const ModelSpace space = ModelSpace::from(p);
    TransitionStore store(space, 3000);
    const auto coefficient = [](int out, int in) { return 0.01 * (1 + out) - 0.003 * in * (out % 3 == 0 ? 1 : -1); };
    const auto step = [&](const StateVec& s, int a) {  // Δs (S of them) and r, as one linear map
        std::array<double, S + 1> y{};
        for (int o = 0; o <= S; ++o) {
            y[std::size_t(o)] = 0.05 * o - 0.02;
            for (int j = 0; j < S; ++j) y[std::size_t(o)] += coefficient(o, j) * s[std::size_t(j)];
            for (int j = 0; j < A; ++j) y[std::size_t(o)] += coefficient(o, S + j) * p.actions[std::size_t(a)][std::size_t(j)];
        }
        return y;
    };
    Rng rng(41 + S + A);
    const int n = 2000;
    for (int i = 0; i < n; ++i) {
        Transition t;
        for (int j = 0; j < S; ++j) t.s[std::size_t(j)] = rng.uniform(-1, 1);
        t.a = static_cast<int>(rng.below(static_cast<uint32_t>(p.action_count)));
        const auto y = step(t.s, t.a);
        for (int j = 0; j < S; ++j) t.s_next[std::size_t(j)] = t.s[std::size_t(j)] + y[std::size_t(j)];
        t.r = y[S];
        CHECK(store.append(t) == StoreError::ok);
    }
    for (int trial = 0; trial < 50; ++trial) {
        StateVec s{};
        for (int j = 0; j < S; ++j) s[std::size_t(j)] = rng.uniform(-0.7, 0.7);
        const int a = static_cast<int>(rng.below(static_cast<uint32_t>(p.action_count)));
        float q[kMaxModelInputDim];
        space.input(s, a, q);
        std::vector<std::pair<float, uint32_t>> by_distance;
        for (uint32_t i = 0; i < uint32_t(n); ++i) {
            float d2 = 0;
            for (int j = 0; j < L::D; ++j) d2 += (store.input(i)[j] - q[j]) * (store.input(i)[j] - q[j]);
            by_distance.push_back({d2, i});
        }
        std::sort(by_distance.begin(), by_distance.end());
        uint32_t idx[L::K];
        float d2[L::K];
        for (int k = 0; k < L::K; ++k) {
            idx[k] = by_distance[std::size_t(k)].second;
            d2[k] = by_distance[std::size_t(k)].first;
        }
        typename L::Fit fit;
        CHECK(L::fit(q, store, idx, d2, space.period.data(), 1e-9, fit) == PredictStatus::ok);
        const auto truth = step(s, a);
        for (int o = 0; o <= S; ++o) DOUBLES_EQUAL(truth[std::size_t(o)], fit.mean(o), 1e-5);
        DOUBLES_EQUAL(0.0, fit.mean(S + 1), 1e-9);  // never terminal
        for (int o = 0; o < L::O; ++o) CHECK(fit.var(o) < 1e-9);
    }
}
}  // namespace

TEST(Lwr, a_fit_reproduces_a_linear_system_in_every_output_for_each_tasks_dimensions) {
    check_linear_fit_in_dimensions<1, 1>();
    check_linear_fit_in_dimensions<2, 1>();  // pendulum
    check_linear_fit_in_dimensions<4, 1>();  // cart-pole
    check_linear_fit_in_dimensions<4, 2>();  // two-link
    check_linear_fit_in_dimensions<6, 1>();  // cart-double-pole
}

TEST(Lwr, on_noisy_data_the_variance_estimate_is_close_to_the_noise_variance) {
    const double sigma = 0.05;
    auto m = filled_model(10000, sigma, 0.0f, 4);
    auto rd = m->make_reader();
    rd->refresh();
    Rng rng(5);
    double sum_var = 0, sum_rvar = 0;
    const int n = 2000;
    for (int t = 0; t < n; ++t) {
        const StateVec s = inner_query(rng);
        Prediction p;
        CHECK(rd->predict(s, static_cast<int>(rng.below(3)), Readout::mean, rng, p) == PredictStatus::ok);
        sum_var += p.s_sd[0] * p.s_sd[0];
        sum_rvar += p.r_sd * p.r_sd;
    }
    DOUBLES_EQUAL(sigma * sigma, sum_var / n, 0.25 * sigma * sigma);
    DOUBLES_EQUAL(sigma * sigma, sum_rvar / n, 0.25 * sigma * sigma);
}

namespace {
// A model of noisy transitions, a reader on it, and the mean readout at s for action 1: what the
// drawing readouts are compared with.
struct NoisyModelAt {
    Rng rng;
    const StateVec s{0.2, -0.3};
    std::unique_ptr<Model> model = filled_model(5000, 0.05, 0.0f, 6);
    std::unique_ptr<ModelReader> rd = model->make_reader();
    Prediction mean;
    explicit NoisyModelAt(uint64_t seed) : rng(seed) {
        rd->refresh();
        CHECK(rd->predict(s, 1, Readout::mean, rng, mean) == PredictStatus::ok);
    }
};
}  // namespace

TEST(Lwr, stochastic_readout_scatters_around_the_mean_with_the_predicted_spread) {
    NoisyModelAt m(7);
    double sum = 0, sum2 = 0;
    const int n = 4000;
    for (int i = 0; i < n; ++i) {
        Prediction p;
        CHECK(m.rd->predict(m.s, 1, Readout::stochastic, m.rng, p) == PredictStatus::ok);
        sum += p.s_next[0];
        sum2 += (p.s_next[0] - m.mean.s_next[0]) * (p.s_next[0] - m.mean.s_next[0]);
    }
    DOUBLES_EQUAL(m.mean.s_next[0], sum / n, 4 * m.mean.s_sd[0] / std::sqrt(n));
    DOUBLES_EQUAL(m.mean.s_sd[0], std::sqrt(sum2 / n), 0.1 * m.mean.s_sd[0]);
}

TEST(Lwr, the_mean_state_readout_draws_the_reward_but_not_the_next_state) {
    NoisyModelAt m(10);
    CHECK(m.mean.r_sd > 0.01 && m.mean.s_sd[0] > 0.01);
    double sum2 = 0;
    const int n = 1000;
    for (int i = 0; i < n; ++i) {
        Prediction p;
        CHECK(m.rd->predict(m.s, 1, Readout::mean_state, m.rng, p) == PredictStatus::ok);
        DOUBLES_EQUAL(m.mean.s_next[0], p.s_next[0], 0.0);
        DOUBLES_EQUAL(m.mean.s_next[1], p.s_next[1], 0.0);
        DOUBLES_EQUAL(m.mean.r_mean, p.r_mean, 0.0);
        sum2 += (p.r - m.mean.r) * (p.r - m.mean.r);
    }
    DOUBLES_EQUAL(m.mean.r_sd, std::sqrt(sum2 / n), 0.1 * m.mean.r_sd);
}

namespace {
// p's next state is the one the stochastic readout draws from the stream `before`.
void check_stochastic_next_state(NoisyModelAt& m, const Rng& before, const Prediction& p) {
    Prediction ps;
    Rng same = before;
    CHECK(m.rd->predict(m.s, 1, Readout::stochastic, same, ps) == PredictStatus::ok);
    DOUBLES_EQUAL(ps.s_next[0], p.s_next[0], 0.0);
    DOUBLES_EQUAL(ps.s_next[1], p.s_next[1], 0.0);
}
}  // namespace

TEST(Lwr, the_drawn_state_readout_draws_the_next_state_alone_and_reads_reward_and_termination_at_their_means) {
    NoisyModelAt m(11);
    CHECK(m.mean.r_sd > 0.01 && m.mean.s_sd[0] > 0.01);
    double sum2 = 0;
    const int n = 1000;
    for (int i = 0; i < n; ++i) {
        Rng before = m.rng;
        Prediction p;
        CHECK(m.rd->predict(m.s, 1, Readout::drawn_state, m.rng, p) == PredictStatus::ok);
        // The same next state as the stochastic readout's from the same stream ...
        check_stochastic_next_state(m, before, p);
        // ... and nothing else drawn: two normals, one per state dimension.
        before.normal();
        before.normal();
        for (int w = 0; w < 4; ++w) CHECK(before.state().s[w] == m.rng.state().s[w]);
        DOUBLES_EQUAL(m.mean.r_mean, p.r, 0.0);
        CHECK_EQUAL(m.mean.terminal, p.terminal);
        sum2 += (p.s_next[0] - m.mean.s_next[0]) * (p.s_next[0] - m.mean.s_next[0]);
    }
    DOUBLES_EQUAL(m.mean.s_sd[0], std::sqrt(sum2 / n), 0.1 * m.mean.s_sd[0]);
}

TEST(Lwr, the_mean_reward_readout_draws_the_next_state_and_the_termination_but_not_the_reward) {
    NoisyModelAt m(12);
    CHECK(m.mean.r_sd > 0.01 && m.mean.s_sd[0] > 0.01);
    for (int i = 0; i < 1000; ++i) {
        Rng before = m.rng;
        Prediction p;
        CHECK(m.rd->predict(m.s, 1, Readout::mean_reward, m.rng, p) == PredictStatus::ok);
        // The stochastic readout's next state from the same stream, the reward at its mean ...
        check_stochastic_next_state(m, before, p);
        DOUBLES_EQUAL(m.mean.r_mean, p.r, 0.0);
        // ... and then the termination's uniform draw, with no normal for the reward between.
        before.normal();
        before.normal();
        CHECK_EQUAL(before.uniform() < p.terminal_p, p.terminal);
        for (int w = 0; w < 4; ++w) CHECK(before.state().s[w] == m.rng.state().s[w]);
    }
}

namespace {
// 4000 published transitions s' = s on [-1, 1], each terminal with probability p, and a reader.
struct RandomlyEndingModel {
    std::unique_ptr<Model> model = make_lwr_model(testing::synthetic_problem(1), LwrConfig{});
    std::unique_ptr<ModelReader> reader;
    RandomlyEndingModel(double p, Rng& rng) {
        for (int i = 0; i < 4000; ++i) {
            Transition t;
            t.s[0] = rng.uniform(-1, 1);
            t.a = static_cast<int>(rng.below(3));
            t.s_next[0] = t.s[0];
            t.terminal = rng.uniform() < p;
            model->add(t);
        }
        model->publish();
        reader = model->make_reader();
        reader->refresh();
    }
};
struct EndingRate {
    double drawn = 0;   // fraction of predictions that ended
    double mean_p = 0;  // mean of the predicted termination probability
};
// 4000 predictions at states uniform on [-0.8, 0.8].
EndingRate ending_rate(ModelReader& rd, Readout mode, Rng& rng) {
    int ended = 0;
    double p_sum = 0;
    const int n = 4000;
    for (int i = 0; i < n; ++i) {
        Prediction p;
        StateVec s{};
        s[0] = rng.uniform(-0.8, 0.8);
        CHECK(rd.predict(s, 1, mode, rng, p) == PredictStatus::ok);
        CHECK(p.terminal_p >= 0.0 && p.terminal_p <= 1.0);
        ended += p.terminal;
        p_sum += p.terminal_p;
    }
    return {static_cast<double>(ended) / n, p_sum / n};
}
}  // namespace

TEST(Lwr, termination_is_a_linear_probability_read_out_by_a_bernoulli_draw) {
    // Half of the transitions terminate: p ≈ 0.5.
    Rng rng(8);
    RandomlyEndingModel m(0.5, rng);
    const EndingRate e = ending_rate(*m.reader, Readout::stochastic, rng);
    DOUBLES_EQUAL(0.5, e.drawn, 0.05);
    DOUBLES_EQUAL(e.mean_p, e.drawn, 0.04);
}

TEST(Lwr, the_mean_readout_ends_at_a_mean_of_one_half_and_with_drawn_termination_at_its_rate) {
    // 30 % of the transitions terminate at random: p ≈ 0.3 on average, noisy from place to place.
    Rng rng(9);
    RandomlyEndingModel m(0.3, rng);
    const EndingRate e = ending_rate(*m.reader, Readout::mean_drawn_termination, rng);
    DOUBLES_EQUAL(0.3, e.mean_p, 0.05);
    DOUBLES_EQUAL(e.mean_p, e.drawn, 0.03);
    for (double x = -0.8; x <= 0.8; x += 0.01) {
        const StateVec s{x};
        Prediction pm, pd;
        CHECK(m.reader->predict(s, 1, Readout::mean, rng, pm) == PredictStatus::ok);
        CHECK(m.reader->predict(s, 1, Readout::mean_drawn_termination, rng, pd) == PredictStatus::ok);
        DOUBLES_EQUAL(pm.s_next[0], pd.s_next[0], 0.0);  // neither draws the state or the reward
        DOUBLES_EQUAL(pm.r, pd.r, 0.0);
        DOUBLES_EQUAL(pm.terminal_p, pd.terminal_p, 0.0);
        CHECK(pm.terminal == (pm.terminal_p >= 0.5));
    }
}

namespace {
// n transitions of θ' = θ + 0.1 (wrapped), θ uniform on the circle, r = reward(θ), published.
std::unique_ptr<Model> turning_angle_model(const LwrConfig& cfg, int n, double (*reward)(double), Rng& rng) {
    auto m = make_lwr_model(testing::synthetic_problem(1, true), cfg);
    for (int i = 0; i < n; ++i) {
        Transition t;
        t.s[0] = rng.uniform(-M_PI, M_PI);
        t.a = static_cast<int>(rng.below(3));
        t.s_next[0] = wrap_angle(t.s[0] + 0.1);
        t.r = reward(t.s[0]);
        m->add(t);
    }
    m->publish();
    return m;
}

// The mean prediction at θ (action 1), after checking the next state θ + 0.1.
Prediction predict_turn(ModelReader& rd, double th, Rng& rng) {
    StateVec s{};
    s[0] = th;
    Prediction p;
    CHECK(rd.predict(s, 1, Readout::mean, rng, p) == PredictStatus::ok);
    DOUBLES_EQUAL(wrap_angle(th + 0.1), p.s_next[0], 1e-4);
    return p;
}

double abs_angle(double th) { return std::fabs(th); }
double cos_angle(double th) { return std::cos(th); }

// r = |θ| has a kink at ±π, where θ' = θ + 0.1 is smooth. The reward's prediction error at θ.
double kink_reward_error(bool periodic_distance, double th) {
    LwrConfig cfg;
    cfg.eps = 0.0f;
    cfg.periodic_distance = periodic_distance;
    Rng rng(11);
    auto m = turning_angle_model(cfg, 600, abs_angle, rng);
    auto rd = m->make_reader();
    rd->refresh();
    return predict_turn(*rd, th, rng).r - std::fabs(th);
}
}  // namespace

TEST(Lwr, fits_across_plus_minus_pi_on_a_periodic_dimension) {
    // A query at 3.1 has neighbours on both sides of π.
    LwrConfig cfg;
    cfg.eps = 0.0f;
    Rng rng(9);
    auto m = turning_angle_model(cfg, 3000, cos_angle, rng);
    auto rd = m->make_reader();
    rd->refresh();
    for (double th : {3.13, -3.13, 3.0, -3.0}) DOUBLES_EQUAL(std::cos(th), predict_turn(*rd, th, rng).r, 2e-3);
}

TEST(Lwr, plain_distance_keeps_a_neighbourhood_on_its_own_side_of_plus_minus_pi) {
    // Periodic neighbourhoods straddle the kink, and a line through a peak lies below it; plain
    // ones (as the authors' grl) stay on one side, where |θ| is linear and the fit is exact.
    for (double th : {3.12, -3.12}) {
        CHECK(kink_reward_error(true, th) < -0.005);
        DOUBLES_EQUAL(0.0, kink_reward_error(false, th), 1e-4);
    }
}

namespace {
double peaked_reward(const StateVec& s) { return 1 - 4 * s[0] * s[0] - s[1] * s[1] + 0.5 * s[0]; }
// s' = s + 0.1 [s1, -s0] + 0.02 u, r = 1 - 4 s0² - s1² + 0.5 s0 (+ noise): a reward peaked at
// (1/16, 0), as the two-link's is at its goal; 3000 transitions over [-1, 1]².
std::unique_ptr<Model> peaked_reward_model(LwrConfig::RewardFit fit, double noise, uint64_t seed) {
    LwrConfig cfg;
    cfg.eps = 0.0f;
    cfg.reward_fit = fit;
    auto m = make_lwr_model(testing::synthetic_problem(2), cfg);
    Rng rng(seed);
    for (int i = 0; i < 3000; ++i) {
        Transition t;
        t.s[0] = rng.uniform(-1, 1);
        t.s[1] = rng.uniform(-1, 1);
        t.a = static_cast<int>(rng.below(3));
        t.s_next[0] = t.s[0] + 0.1 * t.s[1] + 0.02 * (t.a - 1);
        t.s_next[1] = t.s[1] - 0.1 * t.s[0];
        t.r = peaked_reward(t.s) + noise * rng.normal();
        m->add(t);
    }
    m->publish();
    return m;
}
}  // namespace

TEST(Lwr, the_quadratic_reward_fit_reproduces_a_peaked_reward_where_the_linear_fit_lies_below_it) {
    auto lin = peaked_reward_model(LwrConfig::RewardFit::linear, 0.0, 21);
    auto quad = peaked_reward_model(LwrConfig::RewardFit::quadratic, 0.0, 21);
    auto rl = lin->make_reader(), rq = quad->make_reader();
    rl->refresh();
    rq->refresh();
    Rng rng(22);
    double worst_quad = 0, mean_lin = 0;
    const int n = 200;
    for (int i = 0; i < n; ++i) {
        const StateVec s = inner_query(rng);
        const int a = static_cast<int>(rng.below(3));
        Prediction pl, pq;
        CHECK(rl->predict(s, a, Readout::mean, rng, pl) == PredictStatus::ok);
        CHECK(rq->predict(s, a, Readout::mean, rng, pq) == PredictStatus::ok);
        worst_quad = std::max(worst_quad, std::fabs(pq.r - peaked_reward(s)));
        mean_lin += (pl.r - peaked_reward(s)) / n;
        // Only the reward is refitted: the dynamics are the linear fit's, bit for bit.
        CHECK_EQUAL(pl.s_next[0], pq.s_next[0]);
        CHECK_EQUAL(pl.s_sd[1], pq.s_sd[1]);
        CHECK_EQUAL(pl.terminal_p, pq.terminal_p);
    }
    CHECK_TRUE(worst_quad < 1e-4);  // exact up to the ridge (the reward has no cross term)
    CHECK_TRUE(mean_lin < -2e-3);   // a line through a concave neighbourhood lies below it
}

TEST(Lwr, the_quadratic_reward_fit_estimates_the_noise_variance_of_a_peaked_reward) {
    const double sigma = 0.05;
    auto quad = peaked_reward_model(LwrConfig::RewardFit::quadratic, sigma, 23);
    auto rq = quad->make_reader();
    rq->refresh();
    Rng rng(24);
    double sum_var = 0;
    const int n = 2000;
    for (int i = 0; i < n; ++i) {
        const StateVec s = inner_query(rng);
        Prediction p;
        CHECK(rq->predict(s, static_cast<int>(rng.below(3)), Readout::mean, rng, p) == PredictStatus::ok);
        sum_var += p.r_sd * p.r_sd;
    }
    DOUBLES_EQUAL(sigma * sigma, sum_var / n, 0.25 * sigma * sigma);
}

TEST(Lwr, queries_without_enough_data_fail_with_a_named_result) {
    auto m = make_lwr_model(testing::synthetic_problem(2), LwrConfig{});
    auto rd = m->make_reader();
    Rng rng(10);
    Prediction p;
    StateVec s{};
    rd->refresh();
    CHECK(rd->predict(s, 0, Readout::mean, rng, p) == PredictStatus::no_model);
    for (int i = 0; i < 5; ++i) {
        Transition t;
        t.s[0] = 0.1 * i;
        m->add(t);
    }
    m->publish();
    rd->refresh();
    CHECK(rd->predict(s, 0, Readout::mean, rng, p) == PredictStatus::too_few_neighbours);
    STRCMP_EQUAL("fewer stored transitions than k neighbours", to_string(PredictStatus::too_few_neighbours));
    s[0] = NAN;
    auto full = filled_model(100, 0.0, 0.0f, 11);
    auto rd2 = full->make_reader();
    rd2->refresh();
    CHECK(rd2->predict(s, 0, Readout::mean, rng, p) == PredictStatus::bad_input);
    s[0] = 0;
    CHECK(rd2->predict(s, 7, Readout::mean, rng, p) == PredictStatus::bad_input);
}

TEST(Lwr, a_degenerate_neighbourhood_gives_a_finite_answer_not_nan) {
    // All transitions at the same input: slopes are undetermined, the ridge fixes them at zero.
    auto m = make_lwr_model(testing::synthetic_problem(2), LwrConfig{});
    for (int i = 0; i < 50; ++i) {
        Transition t;
        t.s = {0.3, 0.3};
        t.a = 1;
        t.s_next = {0.4, 0.3};
        t.r = 1.0;
        m->add(t);
    }
    m->publish();
    auto rd = m->make_reader();
    rd->refresh();
    Rng rng(12);
    Prediction p;
    const PredictStatus st = rd->predict(StateVec{0.3, 0.3}, 1, Readout::mean, rng, p);
    CHECK(st == PredictStatus::ok);
    DOUBLES_EQUAL(0.4, p.s_next[0], 1e-6);
    DOUBLES_EQUAL(1.0, p.r, 1e-6);
}

TEST(Lwr, coinciding_neighbours_seen_from_aside_still_give_their_own_outputs) {
    // A plant at rest or a repeated start state stores the same transition many times. Seen from
    // a query beside them, each slope column is collinear with the intercept: a ridge on the
    // intercept too would split the constant between them and predict half of it.
    auto m = make_lwr_model(testing::synthetic_problem(2), LwrConfig{});
    for (int i = 0; i < 50; ++i) {
        Transition t;
        t.s = {0.3, 0.3};
        t.a = 1;
        t.s_next = {0.4, 0.3};
        t.r = 1.0;
        m->add(t);
    }
    m->publish();
    auto rd = m->make_reader();
    rd->refresh();
    Rng rng(13);
    Prediction p;
    CHECK(rd->predict(StateVec{0.35, 0.25}, 1, Readout::mean, rng, p) == PredictStatus::ok);
    DOUBLES_EQUAL(0.35 + 0.1, p.s_next[0], 1e-6);
    DOUBLES_EQUAL(1.0, p.r, 1e-6);
}

TEST(Lwr, a_prediction_allocates_nothing) {
    if (!rtdyna::rt::alloc_counting_active()) return;  // sanitizer build: no counting interposer
    for (auto fit : {LwrConfig::RewardFit::linear, LwrConfig::RewardFit::quadratic}) {
        auto m = filled_model(5000, 0.02, 0.5f, 13, fit);
        auto rd = m->make_reader();
        Rng rng(14);
        Prediction p;
        StateVec s{};
        rd->refresh();
        rd->predict(s, 0, Readout::stochastic, rng, p);  // warm up
        rtdyna::rt::AllocGuard guard;
        int ok = 0;
        for (int i = 0; i < 2000; ++i) {
            rd->refresh();
            s[0] = rng.uniform(-1, 1);
            s[1] = rng.uniform(-1, 1);
            ok += rd->predict(s, static_cast<int>(rng.below(3)), Readout::stochastic, rng, p) == PredictStatus::ok;
        }
        CHECK_EQUAL(0u, guard.allocs().allocations());
        CHECK_EQUAL(0u, guard.allocs().frees);
        CHECK_EQUAL(2000, ok);
    }
}

TEST(Lwr, a_prediction_on_a_periodic_four_dimensional_state_allocates_nothing) {
    // Trees of three or more dimensions with a periodic axis take kd_tree.hpp's own walk of the
    // tree, or, while they are small, its scan of every point: the test above (two dimensions)
    // reaches neither. 600 transitions make trees of about 200 points (scanned), 5000 of about
    // 1700 (walked).
    if (!rtdyna::rt::alloc_counting_active()) return;  // sanitizer build: no counting interposer
    const Problem p = testing::synthetic_problem(4, true);
    for (int size : {600, 5000}) {
        auto m = make_lwr_model(p, LwrConfig{});
        Rng rng(15);
        for (int i = 0; i < size; ++i) {
            Transition t;
            for (int d = 0; d < 4; ++d) t.s[d] = rng.uniform(p.state_lo[d], p.state_hi[d]);
            t.a = static_cast<int>(rng.below(3));
            t.s_next = t.s;
            t.s_next[1] += 0.01 * (t.a - 1);
            t.r = -1.0;
            m->add(t);
        }
        m->publish();
        auto rd = m->make_reader();
        Prediction out;
        StateVec s{};
        rd->refresh();
        CHECK(rd->predict(s, 0, Readout::stochastic, rng, out) == PredictStatus::ok);  // warm up
        rtdyna::rt::AllocGuard guard;
        int ok = 0;
        for (int i = 0; i < 2000; ++i) {
            rd->refresh();
            s[0] = i % 2 ? 3.1 : -3.1;  // near ±π: the search goes around the period
            for (int d = 1; d < 4; ++d) s[d] = rng.uniform(p.state_lo[d], p.state_hi[d]);
            ok += rd->predict(s, static_cast<int>(rng.below(3)), Readout::stochastic, rng, out) == PredictStatus::ok;
        }
        CHECK_EQUAL(0u, guard.allocs().allocations());
        CHECK_EQUAL(0u, guard.allocs().frees);
        CHECK_EQUAL(2000, ok);
    }
}

TEST(Lwr, per_action_trees_find_the_same_neighbours_as_brute_force_over_state_and_action) {
    // Few points of some actions, so that neighbours of other actions are needed too.
    const Problem p = testing::synthetic_problem(2, true);
    LwrConfig cfg;
    cfg.eps = 0.0f;
    cfg.capacity = 2000;
    LwrModel<2, 1> m(p, cfg);
    Rng rng(15);
    for (int i = 0; i < 600; ++i) {
        Transition t;
        t.s[0] = rng.uniform(-M_PI, M_PI);
        t.s[1] = rng.uniform(-1, 1);
        t.a = i % 50 == 0 ? 2 : static_cast<int>(rng.below(2));  // action 2 is rare
        t.s_next = t.s;
        m.add(t);
    }
    m.publish();
    auto base = m.make_reader();
    auto* rd = dynamic_cast<LwrModel<2, 1>::ReaderType*>(base.get());
    CHECK(rd != nullptr);
    rd->refresh();
    const TransitionStore& st = m.store();
    const int K = LwrModel<2, 1>::K;
    for (int t = 0; t < 200; ++t) {
        StateVec s{};
        s[0] = rng.uniform(-M_PI, M_PI);
        s[1] = rng.uniform(-1, 1);
        const int a = static_cast<int>(rng.below(3));
        uint32_t idx[64];
        float d2[64], q[16];
        CHECK_EQUAL(K, rd->knn(s, a, idx, d2, q));
        std::vector<float> all;
        for (std::size_t i = 0; i < st.size(); ++i) {
            const float* x = st.input(i);
            float dth = std::fabs(x[0] - q[0]);
            dth = std::min(dth, 1.0f - dth);
            const float dv = x[1] - q[1], da = x[2] - q[2];
            all.push_back(dth * dth + dv * dv + da * da);
        }
        std::sort(all.begin(), all.end());
        for (int i = 0; i < K; ++i) DOUBLES_EQUAL(all[i], d2[i], 1e-5);
    }
}
