// `learn run`: independent runs per task on worker threads, a progress line per run (and every
// --progress-every seconds within one), the final table (mean and 95 % CI over runs), learning
// curves as CSV and the table as JSON. A run's curve reaches the CSV as soon as it and every run
// before it have finished, so an interrupted batch keeps its finished runs, in the batch's order.
#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <exception>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "firmware_host/common/output_file.hpp"
#include "firmware_host/common/task_registry.hpp"
#include "firmware_host/learn/algo_registry.hpp"
#include "firmware_host/learn/commands.hpp"
#include "firmware_host/learn/realtime_equivalent.hpp"
#include "firmware_host/learn/task_settings.hpp"
#include "learner/experiment.hpp"
#include "learner/statistics.hpp"

namespace rtdyna::fw::learn {

namespace {

int bad(const std::string& msg) {
    std::fprintf(stderr, "learn run: %s\n", msg.c_str());
    return 2;
}

struct RunOutcome {
    learner::RunResult result;
    std::optional<double> rise;
    std::optional<double> end;
    std::string error;  // non-empty: the run failed
    bool finished = false;  // under print_mu
};

struct TaskPlan {
    const TaskEntry* task = nullptr;
    learner::Problem problem;
    double max_time_s = 0;
    double threshold = 0;
};

struct Summary {
    std::string task, algo;
    int runs = 0;
    learner::MeanCI rise, end;
    int rise_reached = 0;
    double wall_s = 0;
    double sim_time_mean_s = 0;
    std::vector<std::pair<std::string, double>> extras;  // averaged AgentStats::extra
    double td_updates_per_run = 0, planning_updates_per_run = 0;
};

std::vector<std::string> split(const std::string& s) {
    std::vector<std::string> out;
    std::string cur;
    for (char c : s) {
        if (c == ',') {
            out.push_back(cur);
            cur.clear();
        } else {
            cur += c;
        }
    }
    out.push_back(cur);
    return out;
}

std::string json_escape(const std::string& s) {
    std::string o;
    for (char c : s) {
        if (c == '"' || c == '\\') o += '\\';
        o += c;
    }
    return o;
}

std::string num(double v) {
    if (!std::isfinite(v)) return "null";
    char b[40];
    std::snprintf(b, sizeof b, "%.10g", v);
    return b;
}

}  // namespace

int run_command(const RunOptions& o) {
    // ---- Validate everything before running anything. ----
    const AlgoInfo* algo = find_algo(o.algo);
    if (!algo) {
        std::string names;
        for (const AlgoInfo* a : all_algos()) names += (names.empty() ? "" : ", ") + a->name;
        return bad("unknown algorithm '" + o.algo + "' (known: " + names + ")");
    }
    if (const std::string err = check_run_range(o.first_run, o.runs); !err.empty()) return bad(err);
    if (o.jobs < 1) return bad("--jobs must be >= 1 (got " + std::to_string(o.jobs) + ")");
    if (o.table_bits < 10 || o.table_bits > 30)
        return bad("--table-bits must be in [10, 30] (got " + std::to_string(o.table_bits) + ")");
    if (o.max_time_s && !(*o.max_time_s > 0.0 && *o.max_time_s <= kMaxSimulatedSeconds))
        return bad("--max-time must be in (0, " + num(kMaxSimulatedSeconds) + "] seconds (got " + num(*o.max_time_s) + ")");
    if (o.threshold && !std::isfinite(*o.threshold)) return bad("--threshold must be finite");
    if (!(o.progress_every_s >= 0.0 && std::isfinite(o.progress_every_s)))
        return bad("--progress-every must be a number of seconds >= 0");
    auto in01 = [](const std::optional<double>& v) { return !v || (*v >= 0.0 && *v <= 1.0); };
    if (!in01(o.gamma)) return bad("--gamma must be in [0, 1]");
    if (!in01(o.lambda)) return bad("--lambda must be in [0, 1]");
    if (!in01(o.epsilon)) return bad("--epsilon must be in [0, 1]");
    if (o.alpha && !(*o.alpha >= 0.0 && std::isfinite(*o.alpha))) return bad("--alpha must be >= 0");
    if (o.q_init && !std::isfinite(*o.q_init)) return bad("--q-init must be finite");
    if (algo->check) {
        const std::string err = algo->check();
        if (!err.empty()) return bad(err);
    }
    if (!o.calibration_file.empty()) {
        if (!algo->calibrates || !algo->calibrates())
            return bad("--calibration-file keeps the K --realtime-equivalent measures: --algo " + o.algo +
                       " with these options measures none");
        if (const std::string err = use_calibration_file(o.calibration_file, o.identity); !err.empty()) return bad(err);
    }

    std::vector<std::string> names;
    if (o.tasks == "all")
        names = {"pendulum", "twolink", "cartdoublepole", "cartpole"};
    else
        names = split(o.tasks);
    std::vector<TaskPlan> plans;
    for (const std::string& n : names) {
        TaskPlan tp;
        tp.task = find_task(n);
        if (!tp.task) return bad("unknown task '" + n + "' (known: " + known_task_names() + ")");
        tp.problem = tp.task->problem;
        if (o.alpha) tp.problem.alpha = *o.alpha;
        if (o.gamma) tp.problem.gamma = *o.gamma;
        if (o.lambda) tp.problem.lambda = *o.lambda;
        if (o.epsilon) tp.problem.epsilon = *o.epsilon;
        if (o.q_init) {
            tp.problem.q_init = *o.q_init;
            tp.problem.q_init_spread = 0.0;
        }
        const TaskSettings* ts = find_task_settings(n);
        if (!ts && (!o.max_time_s || !o.threshold))
            return bad("task '" + n + "' has no default threshold/budget: give --threshold and --max-time");
        tp.max_time_s = o.max_time_s ? *o.max_time_s : ts->default_max_time_s;
        tp.threshold = o.threshold ? *o.threshold : ts->rise_threshold;
        plans.push_back(tp);
    }
    // The files were checked with the flags (output_file_problem) but are opened only once there
    // is something to put in them, so that a batch whose runs all fail leaves an earlier batch's
    // results as they were.
    if (!o.csv.empty() && !o.json.empty() && same_file(o.csv, o.json))
        return bad("--csv and --json name the same file '" + o.csv + "'");
    std::FILE* csv = nullptr;
    bool csv_failed = false;
    // With print_mu held (or before any worker): the CSV, opened and headed on its first curve.
    auto open_csv = [&]() -> bool {
        if (csv || csv_failed) return csv != nullptr;
        csv = std::fopen(o.csv.c_str(), "w");
        if (!csv) {
            csv_failed = true;
            std::fprintf(stderr, "learn: cannot write --csv file '%s': %s\n", o.csv.c_str(), std::strerror(errno));
            return false;
        }
        std::fprintf(csv, "task,algo,run,sim_time_s,test_return\n");
        return true;
    };
    const std::size_t table_size = std::size_t{1} << o.table_bits;

    // ---- Run. ----
    std::vector<Summary> summaries;
    int failures = 0;
    std::mutex print_mu;
    for (const TaskPlan& tp : plans) {
        std::vector<RunOutcome> out(static_cast<std::size_t>(o.runs));
        std::atomic<int> next{0};
        std::atomic<int> done{0};
        int csv_written = 0;                                               // runs [0, csv_written) are in the CSV
        const auto t0 = std::chrono::steady_clock::now();
        // Run i of this batch is run first_run + i of a batch from 1: its seed and its number.
        auto batch_index = [&](int i) { return o.first_run - 1 + i; };
        // Called with print_mu held once run i has finished: append every finished run that has
        // no unfinished run before it, so the file is the same whatever --jobs is.
        auto write_finished_curves = [&](int i) {
            out[static_cast<std::size_t>(i)].finished = true;
            if (o.csv.empty()) return;
            for (; csv_written < o.runs && out[static_cast<std::size_t>(csv_written)].finished; ++csv_written) {
                const RunOutcome& ro = out[static_cast<std::size_t>(csv_written)];
                if (!ro.error.empty() || !open_csv()) continue;
                for (const auto& pt : ro.result.curve)
                    std::fprintf(csv, "%s,%s,%d,%.17g,%.17g\n", tp.task->name, o.algo.c_str(),
                                 batch_index(csv_written) + 1, pt.sim_time_s, pt.test_return);
            }
            if (csv) std::fflush(csv);
        };
        auto worker = [&] {
            for (int i = next++; i < o.runs; i = next++) {
                RunOutcome& ro = out[static_cast<std::size_t>(i)];
                const int index = batch_index(i);
                try {
                    const uint64_t seed = learner::run_seed(o.seed, index);
                    RunContext ctx{*tp.task, tp.problem, *tp.task->env, table_size, index, seed, tp.max_time_s, o.seed};
                    std::unique_ptr<learner::Agent> agent = algo->make(ctx);
                    learner::ExperimentConfig cfg;
                    cfg.max_time_s = tp.max_time_s;
                    cfg.seed = seed;
                    // A line every --progress-every seconds of wall time, at a test trial's end.
                    auto last = std::chrono::steady_clock::now();
                    int trials = 0;
                    auto progress = [&](const learner::CurvePoint& pt) {
                        ++trials;
                        const auto now = std::chrono::steady_clock::now();
                        if (o.quiet || std::chrono::duration<double>(now - last).count() < o.progress_every_s) return;
                        last = now;
                        std::lock_guard<std::mutex> lk(print_mu);
                        std::fprintf(stderr, "[%s %s] run %d: %.0f of %.0f s simulated, %d trials, last test %.2f\n",
                                     tp.task->name, o.algo.c_str(), index + 1, pt.sim_time_s, tp.max_time_s, trials,
                                     pt.test_return);
                    };
                    ro.result = learner::run_experiment(tp.problem, *tp.task->env, *agent, cfg, progress);
                    ro.rise = learner::rise_time(ro.result.curve, tp.threshold);
                    ro.end = learner::end_performance(ro.result.curve);
                } catch (const std::exception& e) {
                    ro.error = e.what();
                }
                const int k = ++done;
                std::lock_guard<std::mutex> lk(print_mu);
                write_finished_curves(i);
                if (!o.quiet || !ro.error.empty()) {
                    if (!ro.error.empty())
                        std::fprintf(stderr, "[%s %s] run %d failed: %s\n", tp.task->name, o.algo.c_str(),
                                     index + 1, ro.error.c_str());
                    else {
                        char rise[32];
                        if (ro.rise) std::snprintf(rise, sizeof rise, "%.1f s", *ro.rise);
                        else std::snprintf(rise, sizeof rise, "not reached");
                        std::printf("[%s %s] run %d (%d/%d done): rise %s, end %.2f, %llu trials, %.0f s simulated, wall %.1f s\n",
                                    tp.task->name, o.algo.c_str(), index + 1, k, o.runs, rise,
                                    ro.end.value_or(NAN),
                                    static_cast<unsigned long long>(ro.result.learning_trials),
                                    ro.result.sim_time_s, ro.result.wall_s);
                        std::fflush(stdout);
                    }
                }
            }
        };
        std::vector<std::thread> threads;
        const int nthreads = std::min(o.jobs, o.runs);
        for (int j = 1; j < nthreads; ++j) threads.emplace_back(worker);
        worker();
        for (auto& t : threads) t.join();
        const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

        Summary s;
        s.task = tp.task->name;
        s.algo = o.algo;
        s.wall_s = wall;
        std::vector<double> rises, ends;
        std::map<std::string, std::pair<double, int>> extra;
        std::vector<std::string> extra_order;
        double sim = 0, td = 0, plan = 0;
        for (int i = 0; i < o.runs; ++i) {
            const RunOutcome& ro = out[static_cast<std::size_t>(i)];
            if (!ro.error.empty()) {
                ++failures;
                continue;
            }
            ++s.runs;
            if (ro.rise) rises.push_back(*ro.rise);
            if (ro.end) ends.push_back(*ro.end);
            sim += ro.result.sim_time_s;
            td += double(ro.result.stats.td_updates);
            plan += double(ro.result.stats.planning_updates);
            for (int k = 0; k < ro.result.stats.extra_count; ++k) {
                const auto& e = ro.result.stats.extra[static_cast<std::size_t>(k)];
                if (!e.name) continue;
                auto [it, inserted] = extra.try_emplace(e.name, 0.0, 0);
                if (inserted) extra_order.push_back(e.name);
                it->second.first += e.value;
                it->second.second += 1;
            }
        }
        s.rise = learner::mean_ci95(rises);
        s.end = learner::mean_ci95(ends);
        s.rise_reached = static_cast<int>(rises.size());
        if (s.runs > 0) {
            s.sim_time_mean_s = sim / s.runs;
            s.td_updates_per_run = td / s.runs;
            s.planning_updates_per_run = plan / s.runs;
        }
        for (const auto& name : extra_order) {
            const auto& [sum, n] = extra[name];
            s.extras.emplace_back(name, sum / n);
        }
        summaries.push_back(s);
    }
    if (csv && std::fclose(csv) != 0) {
        std::fprintf(stderr, "learn: cannot write --csv file '%s': %s\n", o.csv.c_str(), std::strerror(errno));
        csv_failed = true;
    }

    // ---- The final table. ----
    std::printf("\n%-16s %-8s %5s %22s %8s %22s %9s\n", "task", "algo", "runs", "rise s mean (95% CI)",
                "reached", "end perf mean (95% CI)", "wall s");
    for (const Summary& s : summaries) {
        char rise[40], end[40];
        if (s.rise_reached > 0) std::snprintf(rise, sizeof rise, "%.1f (%.1f)", s.rise.mean, s.rise.ci95);
        else std::snprintf(rise, sizeof rise, "-");
        std::snprintf(end, sizeof end, "%.2f (%.2f)", s.end.mean, s.end.ci95);
        std::printf("%-16s %-8s %5d %22s %4d/%-3d %22s %9.1f\n", s.task.c_str(), s.algo.c_str(), s.runs, rise,
                    s.rise_reached, s.runs, end, s.wall_s);
    }
    // Planning throughput (DYNA). Its CPU time per second of control time planned in says whether
    // a lockstep K stands for real time here: one planner needs at most 1.
    for (const Summary& s : summaries) {
        auto extra = [&s](const char* name) -> std::optional<double> {
            for (const auto& [n, v] : s.extras)
                if (n == name) return v;
            return std::nullopt;
        };
        const auto ups = extra("updates_per_s"), k = extra("k_per_step"), cpu = extra("planning_cpu_per_s");
        if (!ups || !k) continue;
        std::printf("%-16s %-8s planning %.4g updates/s, K = %.0f per learning step", s.task.c_str(), s.algo.c_str(),
                    *ups, *k);
        // With the planners on in test trials, the K a lockstep run repeats is per step planned in.
        if (const auto kp = extra("k_per_planned_step"); kp && std::abs(*kp - *k) > 0.5)
            std::printf(" (%.0f per control step planned in)", *kp);
        if (cpu) std::printf(", %.2f planning CPU-s per second planned", *cpu);
        std::printf("\n");
    }
    // Every run failed: an earlier batch's JSON stays as it was (the errors are above).
    const bool any_run = std::any_of(summaries.begin(), summaries.end(), [](const Summary& s) { return s.runs > 0; });
    if (!o.json.empty() && any_run) {
        std::FILE* json = std::fopen(o.json.c_str(), "w");
        if (!json) {
            std::fprintf(stderr, "learn: cannot write --json file '%s': %s\n", o.json.c_str(), std::strerror(errno));
            return 1;
        }
        std::fprintf(json, "[\n");
        for (std::size_t i = 0; i < summaries.size(); ++i) {
            const Summary& s = summaries[i];
            const TaskPlan& tp = plans[i];
            std::fprintf(json,
                         "  {\"task\": \"%s\", \"algo\": \"%s\", \"runs\": %d, \"rise_mean\": %s, "
                         "\"rise_ci95\": %s, \"end_mean\": %s, \"end_ci95\": %s, \"rise_reached\": %d, "
                         "\"wall_s\": %s, \"threshold\": %s, \"max_time_s\": %s, \"sim_time_mean_s\": %s, "
                         "\"seed\": %llu, \"first_run\": %d, \"td_updates_per_run\": %s, \"planning_updates_per_run\": %s",
                         json_escape(s.task).c_str(), json_escape(s.algo).c_str(), s.runs,
                         s.rise_reached ? num(s.rise.mean).c_str() : "null",
                         s.rise_reached ? num(s.rise.ci95).c_str() : "null", num(s.end.mean).c_str(),
                         num(s.end.ci95).c_str(), s.rise_reached, num(s.wall_s).c_str(),
                         num(tp.threshold).c_str(), num(tp.max_time_s).c_str(),
                         num(s.sim_time_mean_s).c_str(), static_cast<unsigned long long>(o.seed), o.first_run,
                         num(s.td_updates_per_run).c_str(), num(s.planning_updates_per_run).c_str());
            for (const auto& [name, v] : s.extras)
                std::fprintf(json, ", \"%s\": %s", json_escape(name).c_str(), num(v).c_str());
            std::fprintf(json, "}%s\n", i + 1 < summaries.size() ? "," : "");
        }
        std::fprintf(json, "]\n");
        if (std::fclose(json) != 0) {
            std::fprintf(stderr, "learn: cannot write --json file '%s': %s\n", o.json.c_str(), std::strerror(errno));
            return 1;
        }
    }
    return failures || csv_failed ? 1 : 0;
}

int list_command() {
    std::printf("tasks:\n");
    for (const TaskEntry& e : all_tasks()) {
        const TaskSettings* ts = find_task_settings(e.name);
        if (ts)
            std::printf("  %-18s %s (rise threshold %g, default --max-time %g s)\n", e.name, e.summary,
                        ts->rise_threshold, ts->default_max_time_s);
        else
            std::printf("  %-18s %s\n", e.name, e.summary);
    }
    std::printf("algorithms:\n");
    for (const AlgoInfo* a : all_algos()) std::printf("  %-18s %s\n", a->name.c_str(), a->summary.c_str());
    return 0;
}

}  // namespace rtdyna::fw::learn
