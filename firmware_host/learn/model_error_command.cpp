// `learn model-error`: how well the LWR model predicts a task's true plant (learner/model_error.hpp),
// on a model filled either with random-action episodes (as bench-planning's) or with what
// SARSA(λ) experiences in its first learning seconds (the data a DYNA run starts planning on).
#include <algorithm>
#include <cstdio>
#include <string>

#include "firmware_host/common/task_registry.hpp"
#include "firmware_host/learn/bench_planning.hpp"
#include "firmware_host/learn/commands.hpp"
#include "firmware_host/learn/lwr_options.hpp"
#include "learner/experiment.hpp"
#include "learner/lwr_model.hpp"
#include "learner/model_error.hpp"
#include "learner/sarsa_lambda.hpp"

namespace rtdyna::fw::learn {

namespace {

int bad(const std::string& msg) {
    std::fprintf(stderr, "learn model-error: %s\n", msg.c_str());
    return 2;
}

// Not the real-time path: feeds every learning transition of a SARSA(λ) run into the model.
class ModelFeeder final : public learner::ExperienceSink {
public:
    explicit ModelFeeder(learner::Model& m) noexcept : m_(m) {}
    void on_start_state(const learner::StateVec& s0, bool test) noexcept override {
        if (!test) m_.add_start_state(s0);
    }
    void on_transition(const learner::Transition& t, bool test) noexcept override {
        if (!test) m_.add(t);
    }

private:
    learner::Model& m_;
};

void print_dims(const char* label, const learner::Problem& p, const learner::StateVec& v, const char* fmt) {
    std::printf("  %-34s", label);
    for (int j = 0; j < p.state_dim; ++j) std::printf(fmt, v[j]);
    std::printf("\n");
}

}  // namespace

int model_error_command(const ModelErrorOptions& o) {
    const TaskEntry* t = find_task(o.task);
    if (!t) return bad("unknown task '" + o.task + "' (see `learn list`)");
    if (o.data != "random" && o.data != "sarsa") return bad("--data must be random or sarsa (got '" + o.data + "')");
    if (o.model_size < 100 || o.model_size > 1000000) return bad("--model-size must be in [100, 10^6]");
    if (o.horizon < 1 || o.horizon > 10000) return bad("--horizon must be in [1, 10000]");
    if (o.queries < 1 || o.queries > 10000000) return bad("--queries must be in [1, 10^7]");
    if (!(o.eps >= 0)) return bad("--knn-eps must be >= 0");
    learner::LwrConfig lc;
    if (const std::string e = set_lwr_options(o.knn_distance, o.reward_fit, lc); !e.empty()) return bad(e);
    const learner::Problem& p = t->problem;
    lc.capacity = static_cast<std::size_t>(o.model_size);
    lc.eps = static_cast<float>(o.eps);
    std::string why;
    auto model = learner::make_lwr_model(p, lc, &why);
    if (!model) return bad(why);

    if (o.data == "random") {
        fill_random_model(*model, p, *t->env, o.model_size, o.seed);
    } else {
        learner::SarsaAgent agent(p, std::size_t{1} << learner::kDefaultTableBits, learner::SarsaConfig::from(p));
        ModelFeeder feed(*model);
        agent.sarsa().set_experience_sink(&feed);
        learner::ExperimentConfig ec;
        ec.max_time_s = static_cast<double>(o.model_size) * p.control_step_s;
        ec.seed = learner::run_seed(o.seed, 0);
        learner::run_experiment(p, *t->env, agent, ec);
        model->publish();
    }
    auto reader = model->make_reader();
    learner::ModelErrorConfig mc;
    mc.queries = o.queries;
    mc.rollouts = std::max(1, o.queries / 10);
    mc.horizon = o.horizon;
    mc.seed = o.seed + 1;
    const learner::ModelError e = learner::measure_model_error(p, *t->env, *reader, mc);

    std::printf("%s: LWR model of %zu transitions (%s data, k = %d, eps %g, %s distance, %s reward fit); %ld one-step queries on planning "
                "trajectories, %ld failed\n",
                o.task.c_str(), model->published_size(), o.data.c_str(), model->neighbours(), o.eps, o.knn_distance.c_str(), o.reward_fit.c_str(), e.queries,
                e.failed);
    std::printf("  %-34s", "state dimension");
    for (int j = 0; j < p.state_dim; ++j) std::printf(" %9d", j);
    std::printf("\n");
    print_dims("one-step RMSE / range", p, e.rmse, " %9.5f");
    print_dims("predicted sd (RMS) / range", p, e.sd_rms, " %9.5f");
    print_dims("within 2 sd (0.95: calibrated)", p, e.within_2sd, " %9.3f");
    std::printf("  reward: RMSE %.4g, bias %+.4g (predicted - true), predicted sd (RMS) %.4g\n", e.reward_rmse,
                e.reward_bias, e.reward_sd_rms);
    for (int q = 0; q < 4; ++q)
        std::printf("  reward quartile %d (%s): true mean %10.4g, bias %+.4g\n", q + 1,
                    q == 0 ? "lowest " : (q == 3 ? "highest" : "       "), e.quartile_true_mean[q],
                    e.quartile_bias[q]);
    std::printf("  open loop, %d steps of random actions, %ld rollouts: return RMSE %.4g (mean |true return| %.4g)\n",
                o.horizon, e.rollouts, e.return_rmse, e.return_true_mean_abs);
    print_dims("state RMSE / range at the last step", p, e.final_rmse, " %9.5f");
    return e.queries > 0 ? 0 : 1;
}

}  // namespace rtdyna::fw::learn
