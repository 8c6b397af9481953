// Setup, supervision and shutdown of an rtdyna run (main thread). See controller.hpp.
#include "firmware_host/common/controller.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <memory>
#include <optional>
#include <stdexcept>
#include <thread>
#include <unistd.h>
#include <vector>

#include "firmware_host/common/checkpoint.hpp"
#include "firmware_host/common/control_cycle.hpp"
#include "firmware_host/common/logger.hpp"
#include "firmware_host/common/report.hpp"
#include "firmware_host/common/safety.hpp"
#include "firmware_host/common/task_registry.hpp"
#include "learner/dyna.hpp"
#include "learner/experiment.hpp"
#include "learner/llfqi.hpp"
#include "learner/lwr_model.hpp"
#include "learner/q_function.hpp"
#include "learner/sarsa_lambda.hpp"
#include "learner/weight_table.hpp"
#include "rt/periodic_loop.hpp"
#include "rt/realtime_setup.hpp"

namespace rtdyna::fw {

double default_rise_threshold(const std::string& task) noexcept {
    if (task == "pendulum" || task == "pendulum-real") return -1000.0;
    if (task == "twolink" || task == "twolink-pickplace") return -100.0;
    if (task == "cartdoublepole") return 90.0;
    if (task == "cartpole") return -1000.0;
    return 0.0;
}

namespace {

// Real experience to the model thread (SPSC ring inside Dyna): learning trials', and of test
// trials' what [learner] model_from_tests lets in (Dyna::offer_*).
// THREAD: control (called by SarsaLambda inside begin_episode/step): noexcept, no allocation.
class DynaFeed final : public learner::ExperienceSink {
public:
    explicit DynaFeed(learner::Dyna* d) noexcept : d_(d) {}
    void on_start_state(const learner::StateVec& s0, bool test) noexcept override {
        if (d_) d_->offer_start_state(s0, test);
    }
    void on_transition(const learner::Transition& t, bool test) noexcept override {
        if (!d_) return;
        d_->offer_transition(t, test);
        if (!test && !t.terminal) d_->note_current_state(t.s_next);
    }

private:
    learner::Dyna* d_;
};

// THREAD: any (relaxed atomic loads inside Dyna::stats()).
uint64_t dyna_updates(const void* ctx) noexcept {
    return ctx ? static_cast<const learner::Dyna*>(ctx)->stats().planning_updates : 0;
}

// THREAD: any (relaxed atomic loads): LLFQI's evaluator updates stand for the planning updates.
uint64_t llfqi_updates(const void* ctx) noexcept {
    return ctx ? static_cast<const learner::LlfqiAgent*>(ctx)->evaluator_updates() : 0;
}

// A board that streams (rig protocol, ODrive) sends a state every state period and a heartbeat
// every heartbeat period: a watchdog that waits less than either trips between any two of them,
// so it never lets an episode start (a 1.1 ms control step with the default 3 stale cycles:
// 3.3 ms against the pendulum board's 5 ms; a heartbeat timeout of 50 ms against its 100 ms).
// A Dynamixel rig answers every poll and sends no heartbeat.
std::string board_timing_problem(const boards::BoardConfig& board, const WatchdogConfig& w, int64_t tick_ns) {
    if (board.protocol == boards::Protocol::Dynamixel) return "";
    const int64_t window_ns = int64_t{w.stale_cycles} * tick_ns;
    if (window_ns <= board.state_period_ns)
        return "the watchdog's stale window, watchdog.stale_cycles (--stale-cycles) " + std::to_string(w.stale_cycles) +
               " x the tick of " + std::to_string(tick_ns / 1000) + " us, is not longer than the board's state period of " +
               std::to_string(board.state_period_ns / 1000) + " us: every state would come too late; give --stale-cycles " +
               std::to_string(board.state_period_ns / tick_ns + 1) + " or more, or a longer tick (--tick-us, --control-step-s)";
    const auto timeout_ns = static_cast<int64_t>(std::llround(w.heartbeat_timeout_s * 1e9));
    if (timeout_ns > 0 && timeout_ns <= board.heartbeat_period_ns)
        return "watchdog.heartbeat_timeout_s = " + std::to_string(w.heartbeat_timeout_s) +
               " is not longer than the board's heartbeat period of " + std::to_string(board.heartbeat_period_ns / 1000000) +
               " ms: every heartbeat would come too late (0: not watched)";
    return "";
}

void line(std::FILE* f, const std::string& s) {
    if (!f) return;
    std::fputs(s.c_str(), f);
    std::fputc('\n', f);
    std::fflush(f);
}

}  // namespace

int run_controller(const Config& cfg, const ControllerHooks& hooks, RunSummary* out_summary) {
    const auto fail = [&](int code, const std::string& msg) {
        line(hooks.err, "rtdyna: error: " + msg);
        return code;
    };

    // The flags' checks hold for a Config built in code too (tests, other front ends).
    if (auto e = validate(cfg)) return fail(2, std::string(to_string(e->kind)) + ": " + e->message);

    // --- Task and learning parameters -------------------------------------------------------
    const TaskEntry* task = task_for_board(cfg.run.board);
    if (!task) return fail(2, "no task for board '" + cfg.run.board + "'");
    const bool llfqi_run = cfg.run.algo == Algo::Llfqi;
    learner::Problem problem = task->problem;
    if (cfg.learner.gamma) problem.gamma = *cfg.learner.gamma;
    if (cfg.learner.lambda) problem.lambda = *cfg.learner.lambda;
    if (cfg.learner.alpha) problem.alpha = *cfg.learner.alpha;
    if (cfg.learner.epsilon) problem.epsilon = *cfg.learner.epsilon;
    if (cfg.run.control_step_s > 0) problem.control_step_s = cfg.run.control_step_s;
    const int64_t step_ns = static_cast<int64_t>(std::llround(problem.control_step_s * 1e9));
    const int64_t tick_ns = cfg.run.tick_us > 0 ? int64_t{cfg.run.tick_us} * 1000 : step_ns;
    if (step_ns <= 0 || step_ns % tick_ns != 0)
        return fail(2, "--tick-us " + std::to_string(cfg.run.tick_us) + " does not divide the control step of " +
                           std::to_string(step_ns / 1000) + " us");
    const int steps_per_trial = learner::steps_per_trial(problem);
    const double threshold =
        std::isnan(cfg.run.rise_threshold) ? default_rise_threshold(task->name) : cfg.run.rise_threshold;
    const int ncpu = std::max(1, static_cast<int>(sysconf(_SC_NPROCESSORS_ONLN)));
    const int ctl_cpu = cfg.run.cpu >= 0 ? cfg.run.cpu : ncpu - 1;
    if (ctl_cpu >= ncpu) return fail(2, "--cpu " + std::to_string(ctl_cpu) + ": this machine has " + std::to_string(ncpu) + " cores");
    // The default (every other core) within the algorithm's limit, on a machine with more cores.
    const int max_planners = llfqi_run ? kMaxLlfqiEvaluators : kMaxDynaPlanners;
    const int planners = cfg.run.algo == Algo::Sarsa ? 0
                         : cfg.run.planners >= 0     ? cfg.run.planners
                                                     : std::clamp(ncpu - 1, 1, max_planners);
    // The board's timing against the tick, before anything is set up (its board config file's
    // errors come here too).
    RigOptions ropt = hooks.rig;
    if (ropt.board_config.empty()) ropt.board_config = cfg.run.board_config;
    boards::BoardConfig board;
    if (const std::string e = resolve_board_config(cfg, ropt, board); !e.empty()) return fail(2, e);
    if (const std::string e = board_timing_problem(board, cfg.watchdog, tick_ns); !e.empty()) return fail(2, e);

    // --- Learner: weight table, Q, SARSA(lambda), DYNA (or LLFQI) -----------------------------
    const std::size_t table_size = std::size_t{1} << cfg.run.table_bits;
    std::unique_ptr<learner::WeightTable> table;
    std::unique_ptr<learner::QFunction> q;
    std::unique_ptr<learner::SarsaLambda> sarsa;
    std::unique_ptr<learner::Dyna> dyna;
    try {
        table = std::make_unique<learner::WeightTable>(table_size);
        learner::initialise_weights(*table, problem, cfg.run.seed);  // a resumed checkpoint overwrites it
        q = std::make_unique<learner::QFunction>(problem, *table);
        sarsa = std::make_unique<learner::SarsaLambda>(*q, learner::SarsaConfig::from(problem));
    } catch (const std::exception& e) {
        return fail(2, std::string("learner setup: ") + e.what());
    }

    // --- Resume -------------------------------------------------------------------------------
    CheckpointMeta want;
    want.board = cfg.run.board;
    want.task = task->name;
    want.algo = to_string(cfg.run.algo);
    // LLFQI has no weight table (the SARSA table of an llfqi run is never used): its checkpoints
    // store none (table_size 0), so they do not carry megabytes of zeros and resuming does not
    // depend on --table-bits, which LLFQI ignores. Its state is TRANSITIONS + TARGETS.
    want.table_size = llfqi_run ? 0 : table_size;
    want.state_dim = static_cast<uint32_t>(problem.state_dim);
    want.action_count = static_cast<uint32_t>(problem.action_count);
    std::optional<Checkpoint> resumed;
    if (!cfg.run.resume.empty()) {
        Checkpoint ck;
        CheckpointResult r = read_checkpoint(cfg.run.resume, ck);
        if (r.ok()) r = check_compatible(ck.meta, want, cfg.run.resume);
        // Refused: say why and stop before anything is written, so the file is never overwritten.
        if (!r.ok()) return fail(2, r.message + " (refused; the file is left as it is)");
        if (!llfqi_run) table->load_all(ck.weights.data());
        resumed = std::move(ck);
    }

    uint64_t seed = cfg.run.seed;
    if (resumed && !resumed->rngs.empty()) {
        rt::Rng r(0);
        r.set_state(resumed->rngs[0]);
        seed = r.next();  // fresh planner streams unless the checkpoint holds theirs (below)
    }
    std::vector<int> planning_cpus;  // DYNA's planners or LLFQI's evaluators: never the control core
    for (int c = 0; c < ncpu; ++c)
        if (c != ctl_cpu) planning_cpus.push_back(c);
    if (cfg.run.algo == Algo::Dyna) {
        learner::DynaConfig dc;
        dc.planners = planners;
        dc.cpus = planning_cpus;
        dc.timing = learner::PlanTiming::free;
        dc.seed = seed * 7919 + 1;
        if (cfg.learner.planning_alpha_ratio) dc.alpha_scale = *cfg.learner.planning_alpha_ratio;
        dc.test_trial_data = cfg.learner.model_from_tests;
        try {
            dyna = std::make_unique<learner::Dyna>(problem, *table, dc, nullptr);
        } catch (const std::exception& e) {
            return fail(2, std::string("DYNA setup: ") + e.what());
        }
        if (resumed) {
            for (const auto& t : resumed->transitions) dyna->model().add(t);
            for (const auto& s : resumed->starts) dyna->model().add_start_state(s);
            if (!resumed->transitions.empty()) dyna->model().publish();
            // The planners' own streams continue where they were (rngs: control thread first,
            // then one per planner) when this run has as many planners as the saved one.
            if (resumed->rngs.size() > 1)
                dyna->set_planner_rng_states({resumed->rngs.begin() + 1, resumed->rngs.end()});
        }
    }
    DynaFeed feed(dyna.get());
    sarsa->set_experience_sink(&feed);

    // LLFQI (Algorithm 3) acts instead of SARSA(lambda): free timing, its evaluators are the
    // planner threads on the non-control cores, and its kd-tree rebuilds run on its own thread
    // there too (learner/llfqi.hpp), so the control thread only queries and appends.
    std::unique_ptr<learner::LlfqiAgent> llfqi;
    if (llfqi_run) {
        learner::LlfqiConfig lc;
        lc.evaluators = planners;
        lc.cpus = planning_cpus;
        lc.timing = learner::LlfqiTiming::free;
        lc.seed = seed * 7919 + 1;
        std::string err;
        try {
            llfqi = learner::make_llfqi(problem, lc, &err);
        } catch (const std::exception& e) {
            err = e.what();
        }
        if (!llfqi) return fail(2, "LLFQI setup: " + err);
        // Before start(): the saved samples and targets, then one inline rebuild (llfqi.hpp).
        // check_compatible admitted only an llfqi file, and the decoder refuses an llfqi file
        // without one target per transition (TargetsMismatch): resumed->targets is there.
        if (resumed && !llfqi->import_samples(resumed->transitions.data(), resumed->targets->data(),
                                              resumed->transitions.size(), &err))
            return fail(2, "checkpoint " + cfg.run.resume + ": LlfqiImportFailed: " + err +
                               " (refused; the file is left as it is)");
    }
    // Planning (DYNA) or evaluation (LLFQI) updates so far. THREAD: any (relaxed loads); the
    // control thread gets the same function and context through CycleDeps.
    uint64_t (*const updates_fn)(const void*) noexcept = dyna ? &dyna_updates : llfqi ? &llfqi_updates : nullptr;
    const void* const updates_ctx = dyna ? static_cast<const void*>(dyna.get()) : llfqi.get();
    const auto planning_updates = [updates_fn, updates_ctx]() noexcept {
        return updates_fn ? updates_fn(updates_ctx) : uint64_t{0};
    };

    // --- Rig ------------------------------------------------------------------------------------
    Rig rig;
    // The virtual board runs below the control thread's priority (never above it).
    if (ropt.vboard_prio > 0) ropt.vboard_prio = std::max(1, std::min(ropt.vboard_prio, cfg.run.prio - 1));
    if (const std::string e = open_rig(cfg, *task, ropt, board, rig); !e.empty()) return fail(2, e);

    // --- Logger -----------------------------------------------------------------------------
    LoggerConfig lc;
    lc.dir = cfg.run.log_dir;
    lc.progress = hooks.out;
    lc.best_effort = cfg.run.best_effort;
    lc.write_cycles = hooks.write_cycles;
    std::unique_ptr<rt::PeriodicLoop> loop;
    const rt::PeriodicLoop* loop_ptr = nullptr;
    ProgressSources ps;
    ps.planning_updates = planning_updates;
    ps.overruns = [&loop_ptr] { return loop_ptr ? loop_ptr->stats().overruns : uint64_t{0}; };
    Logger logger(lc, ps);
    if (!logger.error().empty()) return fail(2, logger.error());

    // --- Control cycle ----------------------------------------------------------------------
    CycleDeps deps;
    deps.driver = rig.driver.get();
    deps.bus = rig.can.get();
    deps.agent = llfqi ? static_cast<learner::Agent*>(llfqi.get()) : sarsa.get();
    deps.problem = &problem;
    deps.env = task->env;
    deps.logger = &logger;
    deps.stop = hooks.stop;
    deps.zeroed = hooks.zeroed;
    deps.planning_updates = updates_fn;
    deps.planning_ctx = updates_ctx;
    deps.virtual_reset = true;  // falls back to the reset controller when the board refuses
    CycleParams cp;
    cp.ticks_per_step = static_cast<int>(step_ns / tick_ns);
    cp.tick_ns = tick_ns;
    cp.duration_ns = static_cast<int64_t>(std::llround(cfg.run.duration_s * 1e9));
    cp.steps_per_trial = steps_per_trial;
    cp.test_every = cfg.run.test_every;
    cp.limits = cfg.limits;
    cp.limit_penalty = limit_penalty(cfg.limits, task->task ? task->task->spec().terminal_penalty : 0.0);
    cp.reset = cfg.reset;
    cp.watchdog = WatchdogParams::from(cfg.watchdog, tick_ns);
    auto cycle = std::make_unique<ControlCycle>(deps, cp, cfg.run.seed);
    if (resumed && !resumed->rngs.empty()) cycle->rng().set_state(resumed->rngs[0]);

    // --- Real-time setup (after every allocation above, before the threads) ---------------
    bool best_effort = false;
    rt::RealtimeSetup rts;
    if (hooks.lock_memory) {
        rt::RealtimeOptions ro;
        ro.best_effort = cfg.run.best_effort;
        const rt::RtError e = rts.apply(ro);
        if (e != rt::RtError::ok) {
            if (rt::rt_error_is_privilege(e) && cfg.run.best_effort) {
                best_effort = true;
                line(hooks.err, std::string("rtdyna: warning: ") + rt::rt_error_message(e) + " (running best-effort)");
            } else {
                return fail(rt::rt_exit_status(e, cfg.run.best_effort), std::string(rt::rt_error_message(e)) +
                                                                            " (or run with --best-effort)");
            }
        }
    }

    try {
        if (dyna) dyna->start();
        if (llfqi) llfqi->start();
    } catch (const std::exception& e) {
        if (dyna) dyna->stop();
        if (llfqi) llfqi->stop();
        return fail(2, std::string("learner threads: ") + e.what());
    }
    logger.start();
    if (hooks.on_rig_ready) hooks.on_rig_ready(rig);

    rt::PeriodicConfig pc;
    pc.period_ns = tick_ns;
    pc.cpu = ctl_cpu;
    pc.priority = cfg.run.prio;
    pc.best_effort = cfg.run.best_effort;
    pc.thread_name = "rtdyna-control";
    loop = std::make_unique<rt::PeriodicLoop>(pc);
    loop_ptr = loop.get();
    ControlCycle* cyc = cycle.get();
    line(hooks.out, "rtdyna: " + cfg.run.board + " on " + rig.description + ", " + to_string(cfg.run.algo) + " with " +
                        std::to_string(planners) + (llfqi ? " evaluator(s)" : " planner(s)") + ", control thread on core " + std::to_string(ctl_cpu) +
                        " at SCHED_FIFO " + std::to_string(cfg.run.prio) + ", step " +
                        std::to_string(step_ns / 1000) + " us, tick " + std::to_string(tick_ns / 1000) + " us, logs in " +
                        cfg.run.log_dir + (resumed ? ", resumed from " + cfg.run.resume : ""));
    const rt::RtError le = loop->start([cyc](const rt::CycleInfo& c) noexcept { return cyc->tick(c); });
    const auto shutdown_threads = [&] {
        if (loop) loop->join();
        if (dyna) dyna->stop();
        if (llfqi) llfqi->stop();
        logger.stop();
        rig.stop_vboard();
    };
    if (le != rt::RtError::ok) {
        shutdown_threads();
        return fail(rt::rt_exit_status(le, cfg.run.best_effort),
                    std::string(rt::rt_error_message(le)) + (rt::rt_error_is_privilege(le) ? " (or run with --best-effort)" : ""));
    }
    if (loop->stats().best_effort) best_effort = true;

    // --- Supervision: periodic checkpoints --------------------------------------------------
    const std::string ck_path = cfg.run.log_dir + "/checkpoint.bin";
    const uint64_t base_episodes = resumed ? resumed->meta.episodes : 0;
    const uint64_t base_tests = resumed ? resumed->meta.test_trials : 0;
    const uint64_t base_cycles = resumed ? resumed->meta.cycles : 0;
    const uint64_t base_updates = resumed ? resumed->meta.planning_updates : 0;
    const double base_elapsed = resumed ? resumed->meta.elapsed_s : 0.0;
    const auto checkpoint = [&]() -> CheckpointResult {
        Checkpoint ck;
        ck.meta = want;
        const CycleCounters& cc = cyc->counters();
        ck.meta.episodes = base_episodes + cc.episodes.load(std::memory_order_relaxed);
        ck.meta.test_trials = base_tests + cc.test_trials.load(std::memory_order_relaxed);
        ck.meta.cycles = base_cycles + cc.steps.load(std::memory_order_relaxed);
        ck.meta.planning_updates = base_updates + planning_updates();
        ck.meta.elapsed_s = base_elapsed + static_cast<double>(cyc->elapsed_ns()) * 1e-9;
        ck.meta.last_test_return = cc.last_test_return.load(std::memory_order_relaxed);
        ck.meta.seed = cfg.run.seed;
        ck.meta.written_unix_s = static_cast<int64_t>(std::time(nullptr));
        if (llfqi) {
            // Published rows and relaxed loads of their targets, while the agent runs (llfqi.hpp).
            ck.targets.emplace();
            llfqi->export_samples(ck.transitions, *ck.targets);
        } else {
            ck.weights.resize(table->size());
            table->save(ck.weights.data());
        }
        if (dyna) {
            // Rows below size() are immutable once appended (TransitionStore's contract).
            if (auto* lwr = dynamic_cast<const learner::LwrModelBase*>(&dyna->model())) {
                const learner::TransitionStore& st = lwr->store();
                const std::size_t n = st.size(), ns = st.start_count();
                ck.transitions.reserve(n);
                for (std::size_t i = 0; i < n; ++i) ck.transitions.push_back(st.raw(i));
                for (std::size_t i = 0; i < ns; ++i) ck.starts.push_back(st.start_state(i));
            }
        }
        ck.rngs.push_back(cyc->rng_snapshot());
        if (dyna)
            for (const rt::Rng::State& st : dyna->planner_rng_states()) ck.rngs.push_back(st);
        return write_checkpoint(ck_path, ck);
    };
    const auto t_start = std::chrono::steady_clock::now();
    double next_ck = cfg.run.checkpoint_every_s;
    bool ck_failed = false;
    while (loop->running()) {
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
        const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
        if (hooks.while_running) hooks.while_running(rig, el);
        if (cfg.run.checkpoint_every_s > 0 && el >= next_ck) {
            next_ck += cfg.run.checkpoint_every_s;
            const CheckpointResult r = checkpoint();
            if (!r.ok() && !ck_failed) {
                line(hooks.err, "rtdyna: warning: " + r.message);
                ck_failed = true;
            }
        }
    }
    shutdown_threads();

    // --- Shutdown: checkpoint, histograms, summary, plots ----------------------------------
    const CheckpointResult ckr = checkpoint();
    if (!ckr.ok()) line(hooks.err, "rtdyna: error: " + ckr.message);
    const char* note = best_effort ? "best-effort (no SCHED_FIFO/mlockall): not real-time figures" : nullptr;
    loop->latency().write_histfile((cfg.run.log_dir + "/latency.hist").c_str(), note);
    cyc->wake_to_cmd().write_histfile((cfg.run.log_dir + "/wake_to_cmd.hist").c_str(), note);

    RunSummary s;
    s.board = cfg.run.board;
    s.task = task->name;
    s.algo = to_string(cfg.run.algo);
    s.bus = cfg.run.bus;
    s.log_dir = cfg.run.log_dir;
    s.planners = planners;
    s.exit_reason = to_string(cyc->stop_reason());
    s.duration_s = static_cast<double>(cyc->elapsed_ns()) * 1e-9;
    s.threshold = threshold;
    const auto& eps = logger.episodes();
    s.rise_s = rise_from_episodes(eps, threshold);
    s.final_test_return = final_test_return(eps);
    s.end_performance = end_performance(eps);
    const CycleCounters& cc = cyc->counters();
    s.episodes = cc.episodes.load();
    s.test_trials = cc.test_trials.load();
    s.cycles = cc.ticks.load();
    const uint64_t updates = planning_updates();
    const uint64_t steps = cc.steps.load();
    s.updates_per_s = s.duration_s > 0 ? static_cast<double>(updates) / s.duration_s : 0.0;
    s.k_per_step = steps ? static_cast<double>(updates) / static_cast<double>(steps) : 0.0;
    const rt::LatencyHistogram& lat = loop->latency();
    s.lat_min_us = static_cast<double>(lat.min_ns()) * 1e-3;
    s.lat_p50_us = static_cast<double>(lat.percentile_ns(50)) * 1e-3;
    s.lat_p99_us = static_cast<double>(lat.percentile_ns(99)) * 1e-3;
    s.lat_p999_us = static_cast<double>(lat.percentile_ns(99.9)) * 1e-3;
    s.lat_max_us = static_cast<double>(lat.max_ns()) * 1e-3;
    const rt::LatencyHistogram& w2c = cyc->wake_to_cmd();
    s.wake_to_cmd_p50_us = static_cast<double>(w2c.percentile_ns(50)) * 1e-3;
    s.wake_to_cmd_p99_us = static_cast<double>(w2c.percentile_ns(99)) * 1e-3;
    s.wake_to_cmd_max_us = static_cast<double>(w2c.max_ns()) * 1e-3;
    s.overruns = loop->stats().overruns;
    s.missed_periods = loop->stats().missed_periods;
    s.rt_allocations = cyc->rt_allocations();
    s.rt_minor_faults = cyc->rt_minor_faults();
    s.best_effort = best_effort;
    s.log_dropped = logger.dropped();
    s.watchdog_trips = cyc->watchdog().trips();
    s.limit_hits = cc.limit_hits.load();
    // The control loop has stopped: its driver may be read from this thread now.
    s.foreign_frames = rig.driver->counters().foreign_frames;
    s.decode_errors = rig.driver->counters().decode_error_total();

    // A result that could not be written fails the run (exit 1), as a failed checkpoint does.
    bool results_ok = ckr.ok();
    std::string err;
    if (!write_summary_json(s, cfg.run.log_dir + "/summary.json", err)) {
        line(hooks.err, "rtdyna: error: " + err);
        results_ok = false;
    }
    if (hooks.make_plots) {
        const ReportResult rr = make_report(cfg.run.log_dir);
        if (rr.ok) s.plots = rr.plots;
        else line(hooks.err, "rtdyna: warning: " + rr.message);
    }
    if (!cfg.run.summary_json.empty() && !write_summary_json(s, cfg.run.summary_json, err)) {
        line(hooks.err, "rtdyna: error: " + err);
        results_ok = false;
    }
    if (hooks.out) {
        std::fputs(summary_text(s).c_str(), hooks.out);
        std::fflush(hooks.out);
    }
    if (out_summary) *out_summary = s;

    switch (cyc->stop_reason()) {
        case StopReason::WatchdogGaveUp:
            return fail(1, std::string("watchdog: ") + to_string(cyc->fault()) +
                               " not recovered: stopped with the motors zeroed and the drive disabled");
        case StopReason::ResetTimeout:
            return fail(1, "ResetTimeout: the rig did not reach the start state within " +
                               std::to_string(cfg.reset.timeout_s) + " s; motors zeroed");
        default: break;
    }
    return results_ok ? 0 : 1;
}

}  // namespace rtdyna::fw
