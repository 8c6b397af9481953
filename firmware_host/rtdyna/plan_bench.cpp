// `rtdyna plan-bench CHECKPOINT [SECONDS] [PLANNERS]`: planning throughput without the control
// loop. Loads the weight table and the experienced transitions of a checkpoint into a DYNA
// planner set (same task, same model, same table size) and lets the planners run alone for the
// given time; prints the planning updates per second. make bench-rt sets it next to the
// throughput the same planners reached while the control loop ran.
#include <chrono>
#include <cstdio>
#include <exception>
#include <memory>
#include <string>
#include <thread>
#include <unistd.h>

#include <CLI/CLI.hpp>

#include "firmware_host/common/checkpoint.hpp"
#include "firmware_host/common/cli_numbers.hpp"
#include "firmware_host/common/run_config.hpp"
#include "firmware_host/common/task_registry.hpp"
#include "learner/dyna.hpp"
#include "learner/weight_table.hpp"

namespace {

struct BenchArgs {
    std::string path;
    double seconds = 10.0;
    int planners = 1;
};

// argv[1] is "plan-bench". CLI11, as rtdyna's own flags: a number with trailing characters, an
// extra argument, nan or inf is an error naming it (exit 2), --help prints the usage (exit 0).
// Returns -1 to go on, else the exit status.
int parse_bench_args(int argc, char** argv, BenchArgs& a) {
    using namespace rtdyna;
    CLI::App app{"planning throughput without the control loop: the DYNA planners alone on a checkpoint's "
                 "weight table and transitions",
                 "rtdyna plan-bench"};
    app.set_help_flag("-h,--help", "Print this help and exit");
    app.add_option("CHECKPOINT", a.path, "checkpoint.bin of a DYNA or SARSA run")->required();
    app.add_option("SECONDS", a.seconds, "how long the planners run (default 10)")->check(CLI::Range(0.001, 1e6));
    app.add_option("PLANNERS", a.planners, "planning threads (default 1)")->check(CLI::Range(1, fw::kMaxDynaPlanners));
    try {
        fw::refuse_malformed_numbers(app);
        app.parse(argc - 1, argv + 1);
    } catch (const CLI::CallForHelp&) {
        std::fputs(app.help().c_str(), stdout);
        return 0;
    } catch (const CLI::ParseError& e) {
        std::string what = e.what();
        for (auto& c : what)
            if (c == '\n') c = ' ';
        std::fprintf(stderr, "rtdyna: error: plan-bench: %s (see rtdyna plan-bench --help)\n", what.c_str());
        return 2;
    }
    return -1;
}

}  // namespace

int plan_bench(int argc, char** argv) {
    using namespace rtdyna;
    BenchArgs args;
    if (const int rc = parse_bench_args(argc, argv, args); rc >= 0) return rc;
    const std::string& path = args.path;
    const double seconds = args.seconds;
    const int planners = args.planners;
    fw::Checkpoint ck;
    const fw::CheckpointResult r = fw::read_checkpoint(path, ck);
    if (!r.ok()) {
        std::fprintf(stderr, "rtdyna: error: %s\n", r.message.c_str());
        return 2;
    }
    const fw::TaskEntry* task = fw::find_task(ck.meta.task);
    if (!task) {
        std::fprintf(stderr, "rtdyna: error: checkpoint task '%s' unknown\n", ck.meta.task.c_str());
        return 2;
    }
    try {
        learner::WeightTable table(ck.meta.table_size);
        table.load_all(ck.weights.data());
        learner::DynaConfig dc;
        dc.planners = planners;
        const int ncpu = std::max(1, static_cast<int>(sysconf(_SC_NPROCESSORS_ONLN)));
        for (int c = 0; c < ncpu - 1 || (ncpu == 1 && c == 0); ++c) dc.cpus.push_back(c);  // as rtdyna pins them
        learner::Dyna dyna(task->problem, table, dc, nullptr);
        for (const auto& t : ck.transitions) dyna.model().add(t);
        for (const auto& s : ck.starts) dyna.model().add_start_state(s);
        dyna.model().publish();
        dyna.start();
        const auto t0 = std::chrono::steady_clock::now();
        std::this_thread::sleep_for(std::chrono::duration<double>(seconds));
        const learner::DynaStats st = dyna.stats();
        const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        dyna.stop();
        std::printf("plan-bench: %d planner(s) alone, %zu transitions, %.1f s: %.4g updates/s (%.4g steps/s)\n", planners,
                    ck.transitions.size(), el, static_cast<double>(st.planning_updates) / el,
                    static_cast<double>(st.planning_steps) / el);
        std::printf("{\"updates_per_s\": %.6g, \"planners\": %d, \"transitions\": %zu}\n",
                    static_cast<double>(st.planning_updates) / el, planners, ck.transitions.size());
    } catch (const std::exception& e) {
        std::fprintf(stderr, "rtdyna: error: plan-bench: %s\n", e.what());
        return 2;
    }
    return 0;
}
