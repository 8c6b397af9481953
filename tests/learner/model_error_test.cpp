#include <cmath>
#include <memory>

#include "learner/lwr_model.hpp"
#include "learner/model_error.hpp"
#include "learner/transition_store.hpp"
#include "model_fixtures.hpp"
#include "rt/rng.hpp"

#include <CppUTest/TestHarness.h>

using namespace rtdyna::learner;
using rtdyna::rt::Rng;

namespace {
// One angle on the circle, turned by 0.1 rad per unit of action: linear, so LWR reproduces it.
// The reward is either the action (linear) or -θ'², which peaks at 0 and has a cusp at ±π.
class Circle final : public Environment {
public:
    explicit Circle(bool peaked) : peaked_(peaked) {}
    StateVec start(Rng& rng) const noexcept override { return StateVec{rng.uniform(-M_PI, M_PI)}; }
    Step step(const StateVec& s, int a) const noexcept override {
        Step st;
        st.s_next[0] = wrap_angle(s[0] + 0.1 * (a - 1));
        st.r = reward(s, a, st.s_next);
        return st;
    }
    double reward(const StateVec&, int a, const StateVec& n) const noexcept override {
        return peaked_ ? -n[0] * n[0] : 0.5 * (a - 1);
    }
    bool terminal(const StateVec&) const noexcept override { return false; }

private:
    bool peaked_;
};

std::unique_ptr<Model> model_of(const Problem& p, const Environment& env, int n) {
    LwrConfig cfg;
    cfg.capacity = 4000;
    cfg.eps = 0.0f;
    auto m = make_lwr_model(p, cfg);
    Rng rng(3);
    for (int i = 0; i < n;) {
        StateVec s = env.start(rng);
        m->add_start_state(s);
        for (int k = 0; k < 20 && i < n; ++k, ++i) {
            const int a = static_cast<int>(rng.below(3));
            const Environment::Step st = env.step(s, a);
            m->add(Transition{s, a, st.s_next, st.r, st.terminal});
            s = st.s_next;
        }
    }
    m->publish();
    return m;
}

// The measurement on a Circle model of n transitions, with a small configuration.
ModelError measure_circle(bool peaked, int n) {
    const Problem p = testing::synthetic_problem(1, true);
    const Circle env(peaked);
    auto m = model_of(p, env, n);
    auto rd = m->make_reader();
    ModelErrorConfig c;
    c.queries = 4000;
    c.rollouts = 400;
    c.horizon = 10;
    return measure_model_error(p, env, *rd, c);
}
}  // namespace

TEST_GROUP(ModelError){};

TEST(ModelError, a_linear_plant_with_a_linear_reward_is_predicted_without_error) {
    const ModelError e = measure_circle(false, 1000);
    LONGS_EQUAL(4000, e.queries);
    LONGS_EQUAL(0, e.failed);
    CHECK(e.rmse[0] < 1e-6);
    CHECK(e.reward_rmse < 1e-6);
    CHECK(e.reward_sd_rms < 1e-4);  // nothing left for the stochastic readout to draw
    CHECK(e.rollouts == 400);
    CHECK(e.return_rmse < 1e-5);
    CHECK(e.final_rmse[0] < 1e-6);
}

TEST(ModelError, a_peaked_reward_comes_out_too_low_at_its_peak_and_too_high_at_its_cusp) {
    const ModelError e = measure_circle(true, 600);
    CHECK(e.rmse[0] < 1e-6);  // the dynamics are still exact
    // Quartiles in order of the true reward, each a quarter of the queries.
    CHECK(e.quartile_true_mean[0] < e.quartile_true_mean[1]);
    CHECK(e.quartile_true_mean[2] < e.quartile_true_mean[3]);
    LONGS_EQUAL(1000, e.quartile_count[3]);
    // A linear fit of a concave peak lies below it; across the cusp at ±π it lies above.
    CHECK(e.quartile_bias[3] < 0);
    CHECK(e.quartile_bias[0] > 0);
    CHECK(e.reward_rmse > 0);
    CHECK(e.reward_sd_rms > 1e-3);  // the misfit is read as noise (Eq. 19)
    CHECK(e.return_rmse > 0);
}

TEST(ModelError, a_model_too_small_to_predict_counts_its_failures_and_reports_no_figures) {
    const ModelError e = measure_circle(false, 5);  // k = 4 (1 + 1) = 8 neighbours needed
    LONGS_EQUAL(0, e.queries);
    CHECK(e.failed > 0);
    LONGS_EQUAL(0, e.rollouts);
    CHECK(e.rmse[0] == 0 && e.reward_rmse == 0 && e.return_rmse == 0);
}
