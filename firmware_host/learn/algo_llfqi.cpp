// `--algo llfqi`: parallel locally linear fitted Q-iteration (Algorithm 3, Section IV-C), the
// paper's batch-style comparison in Table II and Figure 7 (learner/llfqi.hpp does the work).
//
// Timing (one of):
//   --lockstep K            the agent grants exactly K evaluator updates per control step
//   --realtime-equivalent   (default) measure the evaluators' sustained update rate on a sample set
//                           of --calibrate-size experienced transitions, then lockstep with
//                           K = rate × control step (the K a real-time run would get)
//   --single-threaded       K updates inline in the agent's step (K from --lockstep or calibration)
// The option names are shared with `--algo dyna` where they mean the same thing (CLI11 allows one
// option per name per subcommand, so this file adds only the names DYNA does not, and reads the
// shared ones through the `run` subcommand after parsing).
#include <CLI/CLI.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <stdexcept>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "firmware_host/learn/algo_registry.hpp"
#include "firmware_host/learn/realtime_equivalent.hpp"
#include "firmware_host/learn/plan_command.hpp"
#include "learner/llfqi.hpp"
#include "learner/experiment.hpp"

namespace rtdyna::fw::learn {
namespace {

using namespace rtdyna::learner;

struct Opts {
    long capacity = 50000;
    long calibrate_size = -1;  // default: min(10000, budget / control step)
    double calibrate_s = 1.0;
    // Shared with dyna (read from the parsed `run` subcommand): see shared().
    CLI::App* run = nullptr;
} opts;

// The options whose names `--algo dyna` already registered (--threads, --lockstep,
// --single-threaded, --realtime-equivalent, --realtime). Registered here only when no other
// algorithm did, so that `--algo llfqi` works with or without algo_dyna.cpp linked in.
struct Shared {
    int threads = 1;
    long lockstep = -1;
    bool single_threaded = false;
    bool realtime_equivalent = false;
    bool realtime = false;
} own;

template <class T>
T get(const char* name, const T& fallback) {
    if (!opts.run) return fallback;
    CLI::Option* o = opts.run->get_option_no_throw(name);
    if (!o || o->count() == 0) return fallback;
    return o->as<T>();
}

Shared shared() {
    Shared s = own;
    s.threads = get<int>("--threads", own.threads);
    s.lockstep = get<long>("--lockstep", own.lockstep);
    s.single_threaded = get<bool>("--single-threaded", own.single_threaded);
    s.realtime_equivalent = get<bool>("--realtime-equivalent", own.realtime_equivalent);
    s.realtime = get<bool>("--realtime", own.realtime);
    return s;
}

std::string check() {
    const Shared s = shared();
    if (s.realtime) return "--algo llfqi has no --realtime mode: use --lockstep K or --realtime-equivalent";
    if (s.lockstep >= 0 && s.realtime_equivalent) return "choose one of --lockstep K, --realtime-equivalent";
    if (!s.single_threaded && (s.threads < 1 || s.threads > LlfqiConfig::kMaxEvaluators))
        return "--threads must be in [1, " + std::to_string(LlfqiConfig::kMaxEvaluators) + "] for llfqi (got " +
               std::to_string(s.threads) + ")";
    if (opts.capacity < 100) return "--llfqi-capacity must be >= 100";
    if (!(opts.calibrate_s > 0 && opts.calibrate_s <= kMaxCalibrateSeconds))
        return "--llfqi-calibrate-seconds must be in (0, " + std::to_string(static_cast<int>(kMaxCalibrateSeconds)) + "]";
    if (opts.calibrate_size > opts.capacity)
        return "--llfqi-calibrate-size must not exceed --llfqi-capacity (" + std::to_string(opts.capacity) + ")";
    return {};
}

LlfqiConfig config_for(const RunContext& ctx, const Shared& s) {
    LlfqiConfig c;
    c.evaluators = s.single_threaded ? 1 : s.threads;
    c.timing = s.single_threaded ? LlfqiTiming::inline_ : LlfqiTiming::lockstep;
    c.capacity = static_cast<std::size_t>(opts.capacity);
    c.seed = ctx.seed ^ 0x5851F42D4C957F2Dull;
    return c;
}

// Sustained evaluator updates per second of this configuration on `size` transitions experienced
// by the agent itself (its Q is still zero, so it explores at random), one rebuild, then the
// evaluators free-running (single-threaded: one evaluator, the same inner loop).
double measure_rate(const RunContext& ctx, const LlfqiConfig& run_cfg, long size) {
    LlfqiConfig c = run_cfg;
    c.timing = LlfqiTiming::free;
    c.capacity = std::max<std::size_t>(c.capacity, static_cast<std::size_t>(size) + 1);
    std::string err;
    std::unique_ptr<LlfqiAgent> a = make_llfqi(ctx.problem, c, &err);
    if (!a) return 0;
    rt::Rng env_rng(ctx.seed + 101), agent_rng(ctx.seed + 103);
    const int trial = steps_per_trial(ctx.problem);
    long n = 0;
    while (n < size) {
        StateVec s = ctx.env.start(env_rng);
        // An episode: actions chosen by the agent, steps of the true plant.
        int cur = a->begin_episode(s, false, agent_rng);
        for (int t = 0; t < trial && n < size; ++t, ++n) {
            const Environment::Step st = ctx.env.step(s, cur);
            s = st.s_next;
            cur = a->step(st.r, s, st.terminal, agent_rng);
            if (st.terminal) break;
        }
        a->end_episode(false);
    }
    TickInfo ti;
    a->tick(ti);  // one rebuild over every sample (evaluators not running yet)
    a->start();
    const auto t0 = std::chrono::steady_clock::now();
    std::this_thread::sleep_for(std::chrono::duration<double>(opts.calibrate_s));
    const uint64_t u = a->stats().planning_updates;
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    a->stop();
    return static_cast<double>(u) / wall;
}

uint64_t k_for(const RunContext& ctx, const LlfqiConfig& cfg, const Shared& s) {
    if (s.lockstep >= 0) return static_cast<uint64_t>(s.lockstep);
    return realtime_equivalent_k(
        ctx, "llfqi", opts.calibrate_size, [&](long size) { return measure_rate(ctx, cfg, size); },
        [&](double rate, long size, uint64_t k) {
            std::printf("[%s llfqi] realtime-equivalent: %.0f evaluator updates/s sustained (%s, %d thread%s, %ld "
                        "samples) -> K = %llu per %.3f s control step\n",
                        ctx.task.name, rate, s.single_threaded ? "single-threaded" : "parallel", cfg.evaluators,
                        cfg.evaluators == 1 ? "" : "s", size, static_cast<unsigned long long>(k),
                        ctx.problem.control_step_s);
        });
}

// Adds the K actually used to the agent's figures (the JSON's "k_chosen", as DYNA's).
class ReportingLlfqi final : public Agent {
public:
    explicit ReportingLlfqi(std::unique_ptr<LlfqiAgent> a, uint64_t k) : a_(std::move(a)), k_(k) {}
    const char* name() const noexcept override { return "llfqi"; }
    void start() override { a_->start(); }
    void stop() noexcept override { a_->stop(); }
    // Control thread (forwarded; LlfqiAgent is real-time safe).
    int begin_episode(const StateVec& s0, bool test, rt::Rng& rng) noexcept override {
        return a_->begin_episode(s0, test, rng);
    }
    int step(double r, const StateVec& s, bool terminal, rt::Rng& rng) noexcept override {
        return a_->step(r, s, terminal, rng);
    }
    void end_episode(bool timeout) noexcept override { a_->end_episode(timeout); }
    void tick(const TickInfo& info) noexcept override { a_->tick(info); }
    AgentStats stats() const noexcept override {
        AgentStats s = a_->stats();
        s.add_extra("k_chosen", static_cast<double>(k_));
        return s;
    }

private:
    std::unique_ptr<LlfqiAgent> a_;
    uint64_t k_;
};

void add_options(CLI::App& run) {
    const char* g = "llfqi";
    opts.run = &run;
    // Shared names: only if no other algorithm (dyna) registered them already.
    if (!run.get_option_no_throw("--threads"))
        run.add_option("--threads", own.threads, "llfqi: evaluation threads P")->group(g);
    if (!run.get_option_no_throw("--lockstep"))
        run.add_option("--lockstep", own.lockstep, "llfqi: exactly K evaluator updates per control step")
            ->group(g)
            ->check(CLI::Range(1L, kMaxLockstepK));
    if (!run.get_option_no_throw("--single-threaded"))
        run.add_flag("--single-threaded", own.single_threaded, "llfqi: updates inline in the agent's step")->group(g);
    if (!run.get_option_no_throw("--realtime-equivalent"))
        run.add_flag("--realtime-equivalent", own.realtime_equivalent,
                     "llfqi (default timing): measure the update rate, then lockstep with K = rate x step")
            ->group(g);
    if (!run.get_option_no_throw("--realtime"))
        run.add_flag("--realtime", own.realtime, "(not supported by llfqi)")->group(g);
    run.add_option("--llfqi-capacity", opts.capacity, "llfqi: samples stored (preallocated with their caches)")
        ->group(g)
        ->capture_default_str();
    run.add_option("--llfqi-calibrate-size", opts.calibrate_size,
                   "llfqi: samples for the rate measurement (default min(10000, budget/step))")
        ->group(g)
        ->check(CLI::Range(kMinCalibrateSize, kMaxCalibrateSize));
    run.add_option("--llfqi-calibrate-seconds", opts.calibrate_s, "llfqi: length of the rate measurement")
        ->group(g)
        ->capture_default_str();

    // `learn plan` / `learn report` (the reproduction), attached through `run`'s parent.
    if (CLI::App* app = run.get_parent()) add_reproduction_commands(*app);
}

const bool registered = register_algo({
    "llfqi",
    "parallel locally linear fitted Q-iteration (Algorithm 3): LWR over sample targets, P evaluators",
    add_options,
    check,
    [](const RunContext& ctx) -> std::unique_ptr<Agent> {
        const Shared s = shared();
        const LlfqiConfig cfg = config_for(ctx, s);
        LlfqiConfig c = cfg;
        c.k_per_step = k_for(ctx, cfg, s);
        std::string err;
        std::unique_ptr<LlfqiAgent> a = make_llfqi(ctx.problem, c, &err);
        if (!a) throw std::runtime_error("llfqi: " + err);
        return std::make_unique<ReportingLlfqi>(std::move(a), c.k_per_step);
    },
    false,
    [] { return shared().lockstep < 0; },
    {"--threads", "--lockstep", "--single-threaded", "--realtime-equivalent", "--realtime"},  // see Shared
});

}  // namespace
}  // namespace rtdyna::fw::learn
