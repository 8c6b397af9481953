#include "learner/model_error.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include "learner/experiment.hpp"
#include "learner/transition_store.hpp"

namespace rtdyna::learner {

namespace {

// Predicted minus true, as a fraction of dimension j's range (angles the short way round).
double scaled_error(const Problem& p, int j, double predicted, double truth) noexcept {
    double d = predicted - truth;
    if (p.periodic[j]) d = wrap_angle(d);
    return d / (p.state_hi[j] - p.state_lo[j]);
}

int random_action(const Problem& p, rt::Rng& rng) noexcept {
    return static_cast<int>(rng.below(static_cast<uint32_t>(p.action_count)));
}

struct RewardPair {
    double truth, error;
};

void one_step(const Problem& p, const Environment& env, ModelReader& rd, const ModelErrorConfig& cfg, rt::Rng& rng,
              ModelError& out) {
    const int D = p.state_dim, trial = steps_per_trial(p);
    std::vector<RewardPair> rewards;
    rewards.reserve(static_cast<std::size_t>(cfg.queries));
    StateVec se{}, sd2{}, in2{};
    double r_sd2 = 0;
    StateVec s{};
    bool in_trajectory = false;
    int len = 0;
    long attempts = 0;
    while (out.queries < cfg.queries && attempts++ < 20L * cfg.queries) {
        if (!in_trajectory) {
            if (!rd.random_start_state(rng, s)) break;
            in_trajectory = true;
            len = 0;
        }
        const int a = random_action(p, rng);
        Prediction mean, drawn;
        if (rd.predict(s, a, Readout::mean, rng, mean) != PredictStatus::ok) {
            ++out.failed;
            in_trajectory = false;
            continue;
        }
        const Environment::Step truth = env.step(s, a);
        for (int j = 0; j < D; ++j) {
            const double e = scaled_error(p, j, mean.s_next[j], truth.s_next[j]);
            const double sd = mean.s_sd[j] / (p.state_hi[j] - p.state_lo[j]);
            se[j] += e * e;
            sd2[j] += sd * sd;
            if (std::fabs(e) <= 2.0 * sd) in2[j] += 1.0;
        }
        rewards.push_back({truth.r, mean.r - truth.r});
        r_sd2 += mean.r_sd * mean.r_sd;
        ++out.queries;
        // Go on as a planner would: the stochastic readout, to a predicted end or the trial length.
        if (truth.terminal || rd.predict(s, a, Readout::stochastic, rng, drawn) != PredictStatus::ok ||
            drawn.terminal || ++len >= trial) {
            in_trajectory = false;
            continue;
        }
        s = drawn.s_next;
    }
    if (out.queries == 0) return;
    const double n = static_cast<double>(out.queries);
    for (int j = 0; j < D; ++j) {
        out.rmse[j] = std::sqrt(se[j] / n);
        out.sd_rms[j] = std::sqrt(sd2[j] / n);
        out.within_2sd[j] = in2[j] / n;
    }
    double r_se = 0, r_sum = 0;
    for (const RewardPair& r : rewards) {
        r_se += r.error * r.error;
        r_sum += r.error;
    }
    out.reward_rmse = std::sqrt(r_se / n);
    out.reward_bias = r_sum / n;
    out.reward_sd_rms = std::sqrt(r_sd2 / n);
    std::sort(rewards.begin(), rewards.end(), [](const RewardPair& x, const RewardPair& y) { return x.truth < y.truth; });
    for (std::size_t i = 0; i < rewards.size(); ++i) {
        const std::size_t q = 4 * i / rewards.size();  // < 4, since i < size
        out.quartile_bias[q] += rewards[i].error;
        out.quartile_true_mean[q] += rewards[i].truth;
        ++out.quartile_count[q];
    }
    for (int q = 0; q < 4; ++q)
        if (out.quartile_count[q] > 0) {
            out.quartile_bias[q] /= static_cast<double>(out.quartile_count[q]);
            out.quartile_true_mean[q] /= static_cast<double>(out.quartile_count[q]);
        }
}

void open_loop(const Problem& p, const Environment& env, ModelReader& rd, const ModelErrorConfig& cfg, rt::Rng& rng,
               ModelError& out) {
    const int D = p.state_dim;
    double ret_se = 0, ret_abs = 0;
    StateVec fin{};
    for (int i = 0; i < cfg.rollouts; ++i) {
        StateVec sm{};
        if (!rd.random_start_state(rng, sm)) return;
        StateVec st = sm;
        double rm = 0, rt_sum = 0;
        bool ok = true;
        for (int h = 0; h < cfg.horizon; ++h) {
            const int a = random_action(p, rng);
            Prediction pm;
            if (rd.predict(sm, a, Readout::mean, rng, pm) != PredictStatus::ok) {
                ok = false;
                break;
            }
            const Environment::Step truth = env.step(st, a);
            rm += pm.r;
            rt_sum += truth.r;
            sm = pm.s_next;
            st = truth.s_next;
            if (truth.terminal || pm.terminal) break;
        }
        if (!ok) {
            ++out.failed;
            continue;
        }
        ret_se += (rm - rt_sum) * (rm - rt_sum);
        ret_abs += std::fabs(rt_sum);
        for (int j = 0; j < D; ++j) {
            const double e = scaled_error(p, j, sm[j], st[j]);
            fin[j] += e * e;
        }
        ++out.rollouts;
    }
    if (out.rollouts == 0) return;
    const double n = static_cast<double>(out.rollouts);
    out.return_rmse = std::sqrt(ret_se / n);
    out.return_true_mean_abs = ret_abs / n;
    for (int j = 0; j < D; ++j) out.final_rmse[j] = std::sqrt(fin[j] / n);
}

}  // namespace

ModelError measure_model_error(const Problem& p, const Environment& env, ModelReader& reader,
                               const ModelErrorConfig& cfg) {
    ModelError out;
    rt::Rng rng(cfg.seed);
    reader.refresh();
    one_step(p, env, reader, cfg, rng, out);
    open_loop(p, env, reader, cfg, rng, out);
    return out;
}

}  // namespace rtdyna::learner
