// `--algo dyna`: parallel DYNA (Algorithm 1) with the variants of Table II, and the
// `bench-planning` subcommand (added to the program through the `run` subcommand's parent, so
// that main.cpp stays as it is).
//
// Timing (one of):
//   --lockstep K            the agent waits for exactly K planning steps per control step
//   --realtime              the agent steps at the control period in wall-clock time, planners free
//                           (test trials too with --plan-in-tests, as on a rig; else unpaced)
//   --realtime-equivalent   (default) measure K, then lockstep with it: --calibrate random-model
//                           (default) takes the planners' rate per CPU-second on a model of
//                           --calibrate-size random-action transitions × the control step;
//                           --calibrate realtime-run the K one real-time run made over the budget;
//                           --calibrate lockstep-run the planning rate per CPU-second of one
//                           lockstep run of the budget (at the random-model K) × the control step
//   --single-threaded       plan inline in the agent's step (K from --lockstep or the calibration)
#include <CLI/CLI.hpp>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>

#include "firmware_host/common/cli_numbers.hpp"
#include "firmware_host/common/output_file.hpp"
#include "firmware_host/learn/algo_registry.hpp"
#include "firmware_host/learn/bench_planning.hpp"
#include "firmware_host/learn/choice.hpp"
#include "firmware_host/learn/commands.hpp"
#include "firmware_host/learn/lwr_options.hpp"
#include "firmware_host/learn/realtime_equivalent.hpp"
#include "learner/dyna.hpp"
#include "learner/dyna_agent.hpp"
#include "learner/dyna_planner.hpp"
#include "learner/experiment.hpp"
#include "learner/lwr_model.hpp"
#include "learner/perfect_model.hpp"
#include "learner/test_trial_data_names.hpp"
#include "learner/sogp_model.hpp"
#include "learner/q_function.hpp"
#include "learner/sarsa_lambda.hpp"
#include "learner/weight_table.hpp"
#include "rt/periodic_loop.hpp"
#include "rt/realtime_setup.hpp"

namespace rtdyna::fw::learn {
namespace {

// The rate measurement's clock starts after this much planning. Without it the pendulum's 1.5 s
// measurement read 17 % below a 5 s one and below bench-planning's (about 800 000 against
// 960 000 steps per CPU-second, five tries each; docs/RESULTS.md). Why its first tenths of a
// second are slow is not known (not page faults: the table is zero-filled when it is made); the
// cart-double-pole's rate does not move with the warm-up.
constexpr int kCalibrationWarmupMs = 500;

using namespace rtdyna::learner;

struct Opts {
    int threads = 1;
    std::string readout = "stochastic";
    std::string start = "experienced";
    bool known_reward = false;
    bool mean_reward = false;
    double reward_sd_bonus = 0.0;
    double reward_scale = 1.0, reward_offset = 0.0;
    bool perfect_model = false;
    std::string model = "lwr";
    bool single_threaded = false;
    long lockstep = -1;
    bool realtime = false;
    bool realtime_equivalent = false;
    std::string calibrate = "random-model";
    long calibrate_size = -1;     // default: min(10000, budget / control step)
    double calibrate_s = 1.5;
    long capacity = 100000;
    double eps = 0.5;
    std::string knn_distance = "periodic";
    std::string reward_fit = "linear";
    std::string knn_search = "automatic";
    double plan_alpha_scale = 0.1;  // Section VI: planning alpha = agent alpha / 10
    std::optional<double> plan_epsilon;  // unset: the agent's (Table I), as Algorithm 1 plans
    bool plan_in_tests = false;
    std::string model_from_tests = "none";
    bool without_learning_transitions = false;
    int episode_steps = 0;
    double rebuild_every_s = 1.0;  // Algorithm 1: the model thread at 1 Hz
    std::string out_of_range = "plan-on";
    std::string cpus;
} opts;

BenchPlanningOptions bench_opts;
CLI::App* run_app = nullptr;

// Options shared with other algorithms (llfqi registers the same names when they are free):
// whoever added one, read its parsed value from the command line.
void sync_shared() {
    if (!run_app) return;
    if (auto* o = run_app->get_option_no_throw("--threads"); o && o->count()) opts.threads = o->as<int>();
    if (auto* o = run_app->get_option_no_throw("--lockstep"); o && o->count()) opts.lockstep = o->as<long>();
    auto flag = [](const char* name, bool& v) {
        if (auto* o = run_app->get_option_no_throw(name)) v = o->count() > 0;
    };
    flag("--single-threaded", opts.single_threaded);
    flag("--realtime", opts.realtime);
    flag("--realtime-equivalent", opts.realtime_equivalent);
}

constexpr Choice<Readout> kReadouts[] = {{"stochastic", Readout::stochastic},
                                         {"mean", Readout::mean},
                                         {"mean-drawn-termination", Readout::mean_drawn_termination},
                                         {"mean-state", Readout::mean_state}};
constexpr Choice<PlanStart> kStarts[] = {{"experienced", PlanStart::experienced_start},
                                         {"current", PlanStart::current_state},
                                         {"random", PlanStart::random_experienced},
                                         {"task", PlanStart::task_start}};
enum class Calibration { random_model, realtime_run, lockstep_run };  // how --realtime-equivalent measures K
constexpr Choice<Calibration> kCalibrations[] = {{"random-model", Calibration::random_model},
                                                 {"realtime-run", Calibration::realtime_run},
                                                 {"lockstep-run", Calibration::lockstep_run}};
constexpr Choice<OutOfRange> kOutOfRange[] = {
    {"plan-on", OutOfRange::plan_on}, {"end", OutOfRange::end_episode}, {"terminal", OutOfRange::terminal}};

std::string check() {
    sync_shared();
    if (opts.model != "lwr" && opts.model != "sogp") return "--model must be 'lwr' or 'sogp' (got '" + opts.model + "')";
    if (opts.model == "sogp" && opts.perfect_model) return "--model sogp and --perfect-model exclude each other";
    if (!std::isfinite(opts.reward_scale) || !std::isfinite(opts.reward_offset))
        return "--plan-reward-scale and --plan-reward-offset must be finite";
    if (!std::isfinite(opts.reward_sd_bonus)) return "--plan-reward-sd-bonus must be finite";
    if ((opts.mean_reward || opts.reward_sd_bonus != 0) && (opts.known_reward || opts.perfect_model))
        return "--mean-reward and --plan-reward-sd-bonus need a learned reward: not with --known-reward or "
               "--perfect-model";
    DynaConfig scratch;  // the choices' values, discarded: config_for() sets them again
    if (std::string e = choose("--readout", opts.readout, kReadouts, scratch.readout); !e.empty()) return e;
    if (std::string e = choose("--start", opts.start, kStarts, scratch.start); !e.empty()) return e;
    const int modes = (opts.lockstep >= 0) + opts.realtime + opts.realtime_equivalent;
    if (modes > 1) return "choose one of --lockstep K, --realtime, --realtime-equivalent";
    if (opts.single_threaded && opts.realtime)
        return "--single-threaded runs with --lockstep K or --realtime-equivalent, not --realtime";
    if (!opts.single_threaded && (opts.threads < 1 || opts.threads > 32))
        return "--threads must be in [1, 32] (got " + std::to_string(opts.threads) + ")";
    if (opts.capacity < 100) return "--model-capacity must be >= 100";
    if (!(opts.eps >= 0)) return "--knn-eps must be >= 0";
    if (std::string e = set_lwr_options(opts.knn_distance, opts.reward_fit, scratch.lwr, opts.knn_search); !e.empty())
        return e;
    if (opts.reward_fit == "quadratic" && (opts.known_reward || opts.perfect_model || opts.model == "sogp"))
        return "--reward-fit quadratic refits the LWR model's learned reward: not with --known-reward, "
               "--perfect-model or --model sogp";
    if (!(opts.plan_alpha_scale >= 0 && opts.plan_alpha_scale <= 1)) return "--plan-alpha-scale must be in [0, 1]";
    if (opts.plan_epsilon && !(*opts.plan_epsilon >= 0 && *opts.plan_epsilon <= 1))
        return "--plan-epsilon must be in [0, 1]";
    if (!(opts.calibrate_s > 0 && opts.calibrate_s <= kMaxCalibrateSeconds))
        return "--calibrate-seconds must be in (0, " + std::to_string(static_cast<int>(kMaxCalibrateSeconds)) + "]";
    if (opts.calibrate_size > opts.capacity)
        return "--calibrate-size must not exceed --model-capacity (" + std::to_string(opts.capacity) + ")";
    Calibration calibration = Calibration::random_model;
    if (std::string e = choose("--calibrate", opts.calibrate, kCalibrations, calibration); !e.empty()) return e;
    if (calibration != Calibration::random_model && (opts.lockstep >= 0 || opts.realtime))
        return "--calibrate chooses the K of --realtime-equivalent: not with --lockstep K or --realtime";
    if (calibration == Calibration::realtime_run && opts.single_threaded)
        return "--calibrate realtime-run needs planning threads: --single-threaded has no real-time mode";
    if (opts.episode_steps < 0) return "--plan-episode-steps must be >= 0 (0: the task's trial length)";
    if (std::string e = choose("--plan-out-of-range", opts.out_of_range, kOutOfRange, scratch.out_of_range);
        !e.empty())
        return e;
    if (std::string e = choose("--model-from-tests", opts.model_from_tests, kTestTrialDataNames, scratch.test_trial_data);
        !e.empty())
        return e;
    if (opts.without_learning_transitions && scratch.test_trial_data != TestTrialData::all)
        return "--model-without-learning-transitions needs --model-from-tests all (else the model learns nothing)";
    std::vector<long> c;
    std::string err;
    if (!opts.cpus.empty() && !parse_ints(opts.cpus, c, err)) return "--cpus: " + err;
    for (long cpu : c)
        if (cpu < 0 || cpu > std::numeric_limits<int>::max() || !rt::cpu_allowed(static_cast<int>(cpu)))
            return "--cpus: CPU " + std::to_string(cpu) + " does not exist or is not in this process's affinity mask";
    return {};
}

// The threads that plan: P, or the agent's own with --single-threaded (the rates' and Ks' count).
int planning_threads() { return opts.single_threaded ? 1 : opts.threads; }

DynaConfig config_for(const RunContext& ctx) {
    DynaConfig c;
    c.planners = opts.single_threaded ? 0 : opts.threads;
    choose("--readout", opts.readout, kReadouts, c.readout);  // each choice validated by check()
    choose("--start", opts.start, kStarts, c.start);
    c.known_reward = opts.known_reward;
    c.mean_reward = opts.mean_reward || opts.reward_sd_bonus != 0;
    c.reward_sd_bonus = opts.reward_sd_bonus;
    c.reward_scale = opts.reward_scale;
    c.reward_offset = opts.reward_offset;
    c.perfect_model = opts.perfect_model;
    c.sogp_model = opts.model == "sogp";
    c.seed = ctx.seed ^ 0xD1B54A32D192ED03ull;
    c.lwr.capacity = static_cast<std::size_t>(opts.capacity);
    c.lwr.eps = static_cast<float>(opts.eps);
    set_lwr_options(opts.knn_distance, opts.reward_fit, c.lwr, opts.knn_search);  // validated by check()
    c.alpha_scale = opts.plan_alpha_scale;
    c.epsilon = opts.plan_epsilon.value_or(-1);  // DynaConfig: < 0 is the agent's
    c.plan_in_test_trials = opts.plan_in_tests;
    choose("--model-from-tests", opts.model_from_tests, kTestTrialDataNames, c.test_trial_data);
    c.learning_trial_transitions = !opts.without_learning_transitions;
    c.episode_steps = opts.episode_steps;
    c.rebuild_every_s = opts.rebuild_every_s;
    choose("--plan-out-of-range", opts.out_of_range, kOutOfRange, c.out_of_range);
    if (!opts.cpus.empty()) {
        std::vector<long> v;
        std::string err;
        parse_ints(opts.cpus, v, err);
        for (long x : v) c.cpus.push_back(static_cast<int>(x));
    }
    if (opts.single_threaded) c.timing = PlanTiming::inline_;
    else if (opts.realtime) c.timing = PlanTiming::free;
    else c.timing = PlanTiming::lockstep;
    return c;
}

// Sustained planning steps per second of this configuration on a model of `size` random-action
// transitions (free-running planners, no rebuilds), measured once per task and reused.
double measure_rate(const RunContext& ctx, const DynaConfig& run_cfg, long size) {
    DynaConfig c = run_cfg;
    c.timing = PlanTiming::free;
    const int threads = planning_threads();
    std::unique_ptr<Model> model;
    if (c.perfect_model) model = std::make_unique<PerfectModel>(ctx.problem, ctx.env, static_cast<std::size_t>(size) + 1);
    else if (c.sogp_model) model = std::make_unique<SogpModel>(ctx.problem, c.sogp);
    else model = make_lwr_model(ctx.problem, c.lwr);
    if (!model) return 0;
    fill_random_model(*model, ctx.problem, ctx.env, size, ctx.seed + 99);
    WeightTable table(ctx.table_size);
    std::vector<std::unique_ptr<Planner>> pl;
    for (int i = 0; i < threads; ++i)
        pl.push_back(std::make_unique<Planner>(ctx.problem, table, *model, c, &ctx.env, nullptr, ctx.seed + 7 + i));
    // The rate of a planning core: steps per second of the planners' own CPU time (the machine
    // is shared; wall-clock time would measure the other jobs too). With P threads: the sum of
    // each thread's rate, i.e. P dedicated cores.
    // The clock starts after kCalibrationWarmupMs of planning.
    std::atomic<bool> measuring{false}, stop{false};
    std::vector<double> rate(static_cast<std::size_t>(threads), 0.0);
    std::vector<std::thread> th;
    for (int i = 0; i < threads; ++i)
        th.emplace_back([&, i] {
            Planner& p = *pl[static_cast<std::size_t>(i)];
            const auto plan_until = [&p](const std::atomic<bool>& flag) {
                while (!flag.load(std::memory_order_relaxed))
                    for (int k = 0; k < 32; ++k) p.step();
            };
            plan_until(measuring);
            const int64_t a = rt::thread_cpu_ns();
            const uint64_t steps0 = p.counters().steps.load();
            plan_until(stop);
            const double cpu = 1e-9 * static_cast<double>(rt::thread_cpu_ns() - a);
            const auto steps = static_cast<double>(p.counters().steps.load() - steps0);
            rate[static_cast<std::size_t>(i)] = cpu > 0 ? steps / cpu : 0.0;
        });
    std::this_thread::sleep_for(std::chrono::milliseconds(kCalibrationWarmupMs));
    measuring = true;
    std::this_thread::sleep_for(std::chrono::duration<double>(opts.calibrate_s));
    stop = true;
    for (auto& t : th) t.join();
    double total = 0;
    for (double r : rate) total += r;
    return total;
}

// One run's agent, owning its weight table and Q-function.
class OwnedDynaAgent final : public Agent {
public:
    OwnedDynaAgent(const RunContext& ctx, const DynaConfig& cfg, uint64_t k, bool realtime)
        : table_(ctx.table_size),
          q_(ctx.problem, table_),
          agent_(q_, SarsaConfig::from(ctx.problem), cfg, k, &ctx.env),
          realtime_(realtime),
          period_(std::chrono::duration_cast<std::chrono::steady_clock::duration>(
              std::chrono::duration<double>(ctx.problem.control_step_s))) {
        initialise_weights(table_, ctx.problem, ctx.seed);
    }
    const char* name() const noexcept override { return "dyna"; }
    void start() override { agent_.start(); }
    void stop() noexcept override { agent_.stop(); }
    int begin_episode(const StateVec& s0, bool test, rt::Rng& rng) noexcept override {
        return agent_.begin_episode(s0, test, rng);
    }
    int step(double r, const StateVec& s, bool terminal, rt::Rng& rng) noexcept override {
        return agent_.step(r, s, terminal, rng);
    }
    void end_episode(bool timeout) noexcept override { agent_.end_episode(timeout); }
    void tick(const TickInfo& info) noexcept override {
        agent_.tick(info);
        // --realtime: every step the planners run in takes its wall-clock period (test trials too
        // with --plan-in-tests), since on a rig a test trial's planning is bought with its time.
        if (realtime_ && agent_.plans_in(info.test_trial)) {
            const auto now = std::chrono::steady_clock::now();
            if (next_.time_since_epoch().count() == 0 || next_ < now - 10 * period_) next_ = now;
            next_ += period_;
            std::this_thread::sleep_until(next_);
        }
    }
    AgentStats stats() const noexcept override {
        AgentStats s = agent_.stats();
        s.add_extra("k_chosen", static_cast<double>(agent_.k_per_step()));
        return s;
    }

private:
    WeightTable table_;
    QFunction q_;
    DynaAgent agent_;
    bool realtime_;
    std::chrono::steady_clock::duration period_;
    std::chrono::steady_clock::time_point next_{};
};

// One learning run of this configuration over the run budget, for a calibration: on a seed of
// its own (no run's: runs count from 0), with a progress line every 10 s of wall time.
learner::RunResult calibration_run(const RunContext& ctx, const char* what, PlanTiming timing, uint64_t k) {
    const uint64_t seed = learner::run_seed(ctx.base_seed, -1);
    RunContext cal = ctx;
    cal.run_index = -1;
    cal.seed = seed;
    DynaConfig c = config_for(cal);
    c.timing = timing;
    const int threads = planning_threads();
    std::printf("[%s dyna] calibrating: one %s run of %.0f s learning time (seed %llu, %d planning thread%s)...\n",
                ctx.task.name, what, ctx.max_time_s, static_cast<unsigned long long>(seed), threads,
                threads == 1 ? "" : "s");
    std::fflush(stdout);
    OwnedDynaAgent agent(cal, c, k, /*realtime=*/timing == PlanTiming::free);
    learner::ExperimentConfig ec;
    ec.max_time_s = ctx.max_time_s;
    ec.seed = seed;
    auto last = std::chrono::steady_clock::now();
    return learner::run_experiment(ctx.problem, ctx.env, agent, ec, [&](const learner::CurvePoint& pt) {
        const auto now = std::chrono::steady_clock::now();
        if (now - last < std::chrono::seconds(10)) return;
        last = now;
        std::fprintf(stderr, "[%s dyna] calibrating: %.0f of %.0f s\n", ctx.task.name, pt.sim_time_s, ctx.max_time_s);
    });
}

double extra_or_zero(const learner::RunResult& r, const char* name) {
    const auto* e = r.stats.find_extra(name);
    return e ? e->value : 0.0;
}

// --calibrate realtime-run: one real-time run (learning trials, and test trials with
// --plan-in-tests, paced at the control period, the planners free); K = the planning steps it made
// per control step planned in. Its model grows as in a learning run, which the random-action
// model does not (docs/RESULTS.md: that calibration's K is 0.68-1.04x a real-time run's). Real
// time is not reproducible, so neither is this K: it is printed, for --lockstep K to repeat the runs.
uint64_t measure_realtime_k(const RunContext& ctx) {
    const learner::RunResult r = calibration_run(ctx, "real-time", PlanTiming::free, 0);
    const double k = extra_or_zero(r, "k_per_planned_step");
    if (!(k >= 1)) throw std::runtime_error("--calibrate realtime-run: the real-time run made no planning steps");
    const auto kk = static_cast<uint64_t>(std::llround(k));
    std::printf("[%s dyna] realtime-equivalent: a real-time run (%.0f s simulated, %.1f s wall, %.2f planning "
                "CPU-s per second) made %.0f planning steps per control step planned in -> K = %llu per %.3f s control step\n",
                ctx.task.name, r.sim_time_s, r.wall_s, extra_or_zero(r, "planning_cpu_per_s"), k,
                static_cast<unsigned long long>(kk), ctx.problem.control_step_s);
    return kk;
}

// --calibrate lockstep-run: one lockstep run at k0 (the random-model calibration's K); K = its
// planners' steps per CPU-second × the control step, × P for P planning threads (P dedicated cores,
// as the random-model rate). The rate is a learning run's, on the model it grows and the states its
// plans visit, which the random-action model misses; and it is read off the planners' own CPU
// clock, so unlike realtime-run it may share the machine, one job per core (with more jobs than
// cores, K fell by up to 14 %). It is the rate at k0, not at K: K moves the policy and so where
// the data lie, a second-order effect (runs at K planned at 0.97-1.03 CPU-s per second). It
// misses what real time costs the planner beyond its CPU time (the cart-double-pole's K came
// 1.07x a real-time run's made a minute later; docs/RESULTS.md).
uint64_t measure_lockstep_k(const RunContext& ctx, uint64_t k0) {
    const PlanTiming timing = opts.single_threaded ? PlanTiming::inline_ : PlanTiming::lockstep;
    const learner::RunResult r = calibration_run(ctx, "lockstep", timing, k0);
    const double k = extra_or_zero(r, "k_per_planned_step"), cpu = extra_or_zero(r, "planning_cpu_per_s");
    if (!(k >= 1) || !(cpu > 0))
        throw std::runtime_error("--calibrate lockstep-run: the lockstep run made no timed planning steps");
    const auto kk = static_cast<uint64_t>(std::llround(planning_threads() * k / cpu));
    std::printf("[%s dyna] realtime-equivalent: a lockstep run at K = %llu (%.0f s simulated, %.1f s wall) planned at "
                "%.3f planning CPU-s per second -> K = %llu per %.3f s control step\n",
                ctx.task.name, static_cast<unsigned long long>(k0), r.sim_time_s, r.wall_s, cpu,
                static_cast<unsigned long long>(kk), ctx.problem.control_step_s);
    return kk;
}

uint64_t k_for(const RunContext& ctx, const DynaConfig& cfg) {
    if (opts.lockstep >= 0) return static_cast<uint64_t>(opts.lockstep);
    if (opts.realtime) return 0;
    Calibration calibration = Calibration::random_model;
    choose("--calibrate", opts.calibrate, kCalibrations, calibration);  // validated by check()
    if (calibration == Calibration::realtime_run)
        return calibrated_k(ctx, "dyna-realtime-run", [&] { return measure_realtime_k(ctx); });
    const uint64_t k0 = realtime_equivalent_k(
        ctx, "dyna", opts.calibrate_size, [&](long size) { return measure_rate(ctx, cfg, size); },
        [&](double rate, long size, uint64_t k) {
            std::printf("[%s dyna] realtime-equivalent: %.0f planning steps per CPU-second (%s, %d thread%s, "
                        "%ld-transition model) -> K = %llu per %.3f s control step\n",
                        ctx.task.name, rate, opts.single_threaded ? "single-threaded" : "parallel",
                        planning_threads(), planning_threads() == 1 ? "" : "s",
                        size, static_cast<unsigned long long>(k), ctx.problem.control_step_s);
        });
    if (calibration == Calibration::lockstep_run)
        return calibrated_k(ctx, "dyna-lockstep-run", [&] { return measure_lockstep_k(ctx, k0); });
    return k0;
}

void add_options(CLI::App& run) {
    const char* g = "dyna";
    run_app = &run;
    if (!run.get_option_no_throw("--threads"))
        run.add_option("--threads", opts.threads, "dyna: planning threads P")->group(g)->capture_default_str();
    run.add_option("--readout", opts.readout,
                   "dyna: LWR readout, stochastic|mean|mean-drawn-termination (s' and r at their means, "
                   "termination drawn from its mean), or mean-state (stochastic but for s' at its mean; a "
                   "diagnostic, the counterpart of --mean-reward)")
        ->group(g)
        ->capture_default_str();
    run.add_option("--start", opts.start,
                   "dyna: planning start states, experienced|current|random, or task (fresh draws from the task's "
                   "start distribution; a diagnostic)")
        ->group(g)
        ->capture_default_str();
    run.add_flag("--known-reward", opts.known_reward, "dyna: plan with the task's true reward and termination")->group(g);
    run.add_flag("--mean-reward", opts.mean_reward,
                 "dyna: plan on the learned reward's mean, not a draw (the next state is still drawn); a diagnostic")
        ->group(g);
    run.add_option("--plan-reward-sd-bonus", opts.reward_sd_bonus,
                   "dyna: plan on the learned reward's mean plus K predicted sd (implies --mean-reward; a diagnostic)")
        ->group(g)
        ->capture_default_str();
    run.add_option("--plan-reward-scale", opts.reward_scale,
                   "dyna: every planned reward r (learned or known) becomes S r + X (a diagnostic)")
        ->group(g)
        ->capture_default_str();
    run.add_option("--plan-reward-offset", opts.reward_offset, "dyna: X in S r + X (see --plan-reward-scale)")
        ->group(g)
        ->capture_default_str();
    run.add_flag("--perfect-model", opts.perfect_model, "dyna: plan on the true plant (Figure 6 reference)")->group(g);
    run.add_option("--model", opts.model, "dyna: learned model, lwr|sogp (Section III-E: 500 basis vectors, w = 0.1)")
        ->group(g)
        ->capture_default_str();
    if (!run.get_option_no_throw("--single-threaded"))
        run.add_flag("--single-threaded", opts.single_threaded, "dyna: plan inline in the agent's step (no threads)")
            ->group(g);
    if (!run.get_option_no_throw("--lockstep"))
        run.add_option("--lockstep", opts.lockstep, "dyna: exactly K planning steps per control step")
            ->group(g)
            ->check(CLI::Range(1L, kMaxLockstepK));
    if (!run.get_option_no_throw("--realtime"))
        run.add_flag("--realtime", opts.realtime,
                     "dyna: learning trials' control steps at the task's period in wall-clock time, the planners "
                     "free-running; test trials run unpaced unless --plan-in-tests paces them too (their time is "
                     "not counted either way)")
            ->group(g);
    if (!run.get_option_no_throw("--realtime-equivalent"))
        run.add_flag("--realtime-equivalent", opts.realtime_equivalent,
                     "dyna (default timing): measure K as --calibrate says, then lockstep with it (the default "
                     "calibration's rate can differ from a learning run's: check the printed planning CPU-s per "
                     "second planned, at most 1 in real time)")
            ->group(g);
    run.add_option("--calibrate", opts.calibrate,
                   "dyna: how --realtime-equivalent measures K: random-model (the planning rate on a model of "
                   "random-action transitions), realtime-run (the K one real-time run of the budget made: as "
                   "long as a run, and as noisy as real time; run nothing else meanwhile) or lockstep-run (the "
                   "planning rate per CPU-second of one lockstep run of the budget at the random-model K: as long "
                   "as a run, read off the planners' CPU clock; at most one job per core meanwhile)")
        ->group(g)
        ->capture_default_str();
    run.add_option("--calibrate-size", opts.calibrate_size,
                   "dyna: model size for the rate measurement (default min(10000, budget/step))")
        ->group(g)
        ->check(CLI::Range(kMinCalibrateSize, kMaxCalibrateSize));
    run.add_option("--calibrate-seconds", opts.calibrate_s,
                   "dyna: length of the rate measurement (after " + std::to_string(kCalibrationWarmupMs) + " ms of warm-up)")
        ->group(g)
        ->capture_default_str();
    run.add_option("--model-capacity", opts.capacity, "dyna: transitions the model can hold")
        ->group(g)
        ->capture_default_str();
    run.add_option("--plan-alpha-scale", opts.plan_alpha_scale,
                   "dyna: planning alpha as a fraction of the agent's (Section VI: 0.1)")
        ->group(g)
        ->capture_default_str();
    run.add_option("--plan-epsilon", opts.plan_epsilon,
                   "dyna: the planners' epsilon-greedy epsilon (default: the agent's, Table I, as Algorithm 1 "
                   "plans with the agent's policy; a diagnostic)")
        ->group(g);
    run.add_flag("--plan-in-tests", opts.plan_in_tests,
                 "dyna: go on planning (K per step; with --realtime, test steps take their period) during "
                 "test trials, as rtdyna's planners do; their time is still not counted")
        ->group(g);
    run.add_option("--model-from-tests", opts.model_from_tests,
                   "dyna: what of a test trial's experience goes to the model: none, starts (its start state, "
                   "as a planning start) or all (and its transitions); the last two are diagnostics: "
                   "experience whose time is not counted")
        ->group(g)
        ->capture_default_str();
    run.add_flag("--model-without-learning-transitions", opts.without_learning_transitions,
                 "dyna: keep the learning trials' transitions out of the model (their start states go in); "
                 "with --model-from-tests all it learns from test trials alone (a diagnostic)")
        ->group(g);
    run.add_option("--plan-episode-steps", opts.episode_steps,
                   "dyna: cut a planning episode after N steps (0: the task's trial length)")
        ->group(g)
        ->capture_default_str();
    run.add_option("--model-rebuild-s", opts.rebuild_every_s,
                   "dyna: seconds of new experience between kd-tree rebuilds, a diagnostic (Algorithm 1's model "
                   "thread runs at 1 Hz; a small model is rebuilt sooner either way)")
        ->group(g)
        ->capture_default_str()
        ->check(above(0, 3600));
    run.add_option("--plan-out-of-range", opts.out_of_range,
                   "dyna: a predicted state outside the ranges: plan-on (the paper's), end (the episode, no update; "
                   "as the authors' grl) or terminal")
        ->group(g)
        ->capture_default_str();
    run.add_option("--knn-eps", opts.eps, "dyna: approximate kNN search epsilon (0 = exact)")
        ->group(g)
        ->capture_default_str();
    run.add_option("--knn-distance", opts.knn_distance,
                   "dyna: LWR neighbour distance on angles: periodic (the shorter way round) or plain "
                   "(Euclidean on wrapped angles, as the authors' grl)")
        ->group(g)
        ->capture_default_str();
    run.add_option("--reward-fit", opts.reward_fit,
                   "dyna: LWR fit of the reward: linear (Eq. 17) or quadratic (squares of the state inputs as "
                   "extra regressors; not the paper's)")
        ->group(g)
        ->capture_default_str();
    const std::string forced_scan = "scan (trees of up to " + std::to_string(learner::KdTree<2>::kScanLimit) + " points)";
    run.add_option("--knn-search", opts.knn_search,
                   "dyna: how each kd-tree finds neighbours: automatic (scan a small tree whole when its walk "
                   "would examine more than a set fraction of the points), " + forced_scan + " or walk; a diagnostic")
        ->group(g)
        ->capture_default_str();
    run.add_option("--cpus", opts.cpus, "dyna: pin planner i to cpus[i % n], e.g. 1 or 0,1")->group(g);

    // `learn bench-planning`, attached to the program through `run`'s parent.
    CLI::App* app = run.get_parent();
    if (!app) return;
    CLI::App* b = app->add_subcommand("bench-planning",
                                      "planning updates/s of the LWR model (kNN / regression / Q update split)");
    b->add_option("--task", bench_opts.task, "task name")->required();
    b->add_option("--model-size", bench_opts.model_size, "transitions in the model")->capture_default_str();
    b->add_option("--threads", bench_opts.threads, "planning threads")->capture_default_str();
    b->add_option("--seconds", bench_opts.seconds, "measurement length")->capture_default_str();
    b->add_option("--steps", bench_opts.steps, "only run this many steps on one thread (for callgrind)")
        ->check(at_least(1));
    b->add_option("--knn-eps", bench_opts.eps, "approximate kNN epsilon")->capture_default_str();
    b->add_option("--seed", bench_opts.seed, "seed")->capture_default_str();
    b->add_option("--leaf-size", bench_opts.leaf_size, "kd-tree leaf size")
        ->capture_default_str()
        ->check(at_least(1));
    b->add_option("--knn-distance", bench_opts.knn_distance, "neighbour distance on angles: periodic or plain")
        ->capture_default_str();
    b->add_option("--reward-fit", bench_opts.reward_fit, "LWR fit of the reward: linear or quadratic")
        ->capture_default_str();
    b->add_option("--knn-search", bench_opts.knn_search,
                  "how each kd-tree finds neighbours: automatic, " + forced_scan + " or walk")
        ->capture_default_str();
    b->add_option("--json", bench_opts.json, "write the figures as JSON")->check(output_file_problem);
    b->callback([] {
        const int rc = bench_planning_command(bench_opts);
        std::fflush(stdout);
        std::exit(rc);
    });
}

const bool registered = register_algo({
    "dyna",
    "parallel DYNA (Algorithm 1): LWR model on a kd-tree, P planning threads, Table II variants",
    add_options,
    check,
    [](const RunContext& ctx) -> std::unique_ptr<Agent> {
        const DynaConfig cfg = config_for(ctx);
        const uint64_t k = k_for(ctx, cfg);
        return std::make_unique<OwnedDynaAgent>(ctx, cfg, k, opts.realtime);
    },
    false,
    [] {
        sync_shared();
        return opts.lockstep < 0 && !opts.realtime;
    },
});

}  // namespace
}  // namespace rtdyna::fw::learn
