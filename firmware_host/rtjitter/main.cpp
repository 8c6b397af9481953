// rtjitter: the loop-latency meter. Runs rt::PeriodicLoop with an empty body (optionally with busy
// threads on the other cores) and reports the wake-up latency distribution, like cyclictest does
// for its own loop, so that the two can be compared on the same machine (make bench-jitter).
#include <sched.h>
#include <time.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <string>

#include "firmware_host/common/cli_numbers.hpp"
#include "firmware_host/common/output_file.hpp"
#include "firmware_host/rtjitter/load.hpp"
#include "firmware_host/rtjitter/report.hpp"
#include "rt/alloc_guard.hpp"
#include "rt/periodic_loop.hpp"
#include "rt/realtime_setup.hpp"

namespace rt = rtdyna::rt;
using namespace rtdyna::fw::rtjitter;

namespace {

struct Options {
    int64_t period_us = 1000;
    double duration_s = 10;
    int cpu = -1;  // -1: not pinned; the last CPU when --cpu is not given
    int prio = 80;
    int load = 0;
    std::string histfile, json;
    bool best_effort = false;
    int64_t hist_bound_us = 10000;
    bool load_only = false;
    bool quiet = false;
};

int last_cpu() {
    cpu_set_t s;
    CPU_ZERO(&s);
    if (sched_getaffinity(0, sizeof s, &s) != 0) return 0;
    int last = 0;
    for (int c = 0; c < CPU_SETSIZE; ++c)
        if (CPU_ISSET(c, &s)) last = c;
    return last;
}

// What the loop thread measures about itself: allocations and faults between the first cycle and
// the last. Written by the loop thread, read by main after join().
struct SelfCheck {
    rt::AllocStats allocs0{};
    rt::AllocStats allocs1{};
    long faults0 = -1;
    long faults1 = -1;
    bool finished = false;
};

// A combination of valid settings that cannot make a run, named ("" if none).
std::string usage_problem(const Options& o) {
    if (!o.histfile.empty() && !o.json.empty() && rtdyna::fw::same_file(o.histfile, o.json))
        return "--histfile " + o.histfile + " and --json " + o.json + " are the same file: one would replace the other";
    // Otherwise a period longer than the run still sleeps that whole period for its one cycle.
    if (std::llround(o.duration_s * 1e6) < o.period_us) {
        char msg[160];
        std::snprintf(msg, sizeof msg, "--duration-s %g is shorter than one --period-us %lld: the run needs at least one period",
                      o.duration_s, static_cast<long long>(o.period_us));
        return msg;
    }
    if (o.load_only && o.load < 1) return "--load-only needs --load N with N >= 1: it runs nothing else";
    return "";
}

// --load-only: just the busy threads, for the cyclictest side of make bench-jitter.
int run_load_only(const Options& o) {
    const std::atomic<bool>& stop = rt::install_stop_signals();
    BusyLoad load(o.load, o.cpu);
    const int64_t end = rt::monotonic_ns() + static_cast<int64_t>(o.duration_s * 1e9);
    while (!stop.load() && rt::monotonic_ns() < end) {
        timespec ts{0, 50'000'000};
        nanosleep(&ts, nullptr);
    }
    return 0;
}

}  // namespace

int main(int argc, char** argv) {
    Options o;
    CLI::App app{"rtjitter: measures the wake-up latency of rtdyna's SCHED_FIFO periodic loop (compare with cyclictest)"};
    CLI::Option* period = app.add_option("--period-us", o.period_us, "loop period in microseconds")->check(CLI::Range(int64_t{10}, int64_t{10'000'000}));
    app.add_option("--duration-s", o.duration_s, "how long to run, in seconds (at least one --period-us)")->check(CLI::Range(0.001, 86400.0 * 7));
    CLI::Option* cpu = app.add_option("--cpu", o.cpu, "CPU to pin the loop to (default: the last one; -1: not pinned); --load avoids it");
    CLI::Option* prio = app.add_option("--prio", o.prio, "SCHED_FIFO priority of the loop")->check(CLI::Range(1, 99));
    app.add_option("--load", o.load, "busy threads to run on the other CPUs meanwhile")->check(CLI::Range(0, 256));
    // Checked at parse time, so that a path that cannot take the results costs no measurement.
    const CLI::Validator writable(rtdyna::fw::output_file_problem, "FILE");
    CLI::Option* histfile = app.add_option("--histfile", o.histfile, "write the latency histogram here (cyclictest --histfile format)")
                                ->check(writable);
    CLI::Option* json = app.add_option("--json", o.json, "write the figures here as one JSON object")->check(writable);
    CLI::Option* best_effort = app.add_flag("--best-effort", o.best_effort, "run without SCHED_FIFO/mlockall if they are not allowed (figures marked)");
    CLI::Option* hist_bound = app.add_option("--hist-bound-us", o.hist_bound_us, "histogram range in microseconds (1 us buckets)")
        ->check(CLI::Range(int64_t{10}, int64_t{1'000'000}));
    // The measurement's own settings would be silently ignored by the load generator.
    app.add_flag("--load-only", o.load_only, "only run the --load threads (N >= 1) for --duration-s (a load generator)")
        ->excludes(period)->excludes(prio)->excludes(histfile)->excludes(json)->excludes(best_effort)->excludes(hist_bound);
    app.add_flag("-q,--quiet", o.quiet, "print only the table");
    try {
        rtdyna::fw::refuse_malformed_numbers(app);
        app.parse(argc, argv);
    } catch (const CLI::CallForHelp& e) {
        return app.exit(e);
    } catch (const CLI::ParseError& e) {
        std::fprintf(stderr, "rtjitter: %s\n", e.what());
        return 2;
    }
    if (cpu->count() == 0) o.cpu = last_cpu();
    if (const std::string problem = usage_problem(o); !problem.empty()) {
        std::fprintf(stderr, "rtjitter: %s\n", problem.c_str());
        return 2;
    }
    if (o.cpu != -1 && !rt::cpu_allowed(o.cpu)) {
        std::fprintf(stderr, "rtjitter: --cpu %d: %s\n", o.cpu, rt::rt_error_message(rt::RtError::invalid_cpu));
        return 2;
    }
    if (o.load_only) return run_load_only(o);

    const std::atomic<bool>& stop = rt::install_stop_signals();
    rt::RealtimeSetup rts;
    rt::RealtimeOptions ro;
    ro.best_effort = o.best_effort;
    const rt::RtError se = rts.apply(ro);
    if (se != rt::RtError::ok) {
        std::fprintf(stderr, "rtjitter: %s%s\n", o.best_effort ? "warning (best-effort): " : "",
                     rt::rt_error_message(se));
        if (rt::rt_exit_status(se, o.best_effort) != 0) return rt::rt_exit_status(se, o.best_effort);
    }

    rt::PeriodicConfig cfg;
    cfg.period_ns = o.period_us * 1000;
    cfg.cpu = o.cpu;
    cfg.priority = o.prio;
    cfg.best_effort = o.best_effort;
    cfg.histogram_bound_us = static_cast<std::size_t>(o.hist_bound_us);
    cfg.thread_name = "rtjitter";
    cfg.max_cycles = static_cast<uint64_t>(std::llround(o.duration_s * 1e6 / static_cast<double>(o.period_us)));
    rt::PeriodicLoop loop(cfg);

    std::unique_ptr<BusyLoad> load;
    if (o.load > 0) load = std::make_unique<BusyLoad>(o.load, o.cpu);

    SelfCheck check;
    const uint64_t last = cfg.max_cycles - 1;
    // Loop thread: the empty body of the meter, plus its own allocation/fault check. The stop
    // signal is watched here (not via cfg.stop_flag) so the final snapshot is always taken.
    // getrusage at the first and last cycle is the only system call; it only lengthens those two
    // bodies, never the wake-up latency being measured.
    const rt::RtError le = loop.start([&check, &stop, last](const rt::CycleInfo& c) noexcept {
        const bool end = c.cycle == last || stop.load(std::memory_order_relaxed);
        if (c.cycle == 0) {
            check.faults0 = rt::thread_minor_faults();
            check.allocs0 = rt::thread_alloc_stats();
        }
        if (end) {
            check.allocs1 = rt::thread_alloc_stats();
            check.faults1 = rt::thread_minor_faults();
            check.finished = true;
            return false;
        }
        return true;
    });
    if (le != rt::RtError::ok) {
        std::fprintf(stderr, "rtjitter: %s\n", rt::rt_error_message(le));
        return 2;  // privileges (without --best-effort) or a bad CPU/priority
    }
    loop.join();
    load.reset();

    const rt::LoopStats st = loop.stats();
    Figures f = figures_from(loop.latency());
    f.overruns = st.overruns;
    f.missed_periods = st.missed_periods;
    f.best_effort = st.best_effort || rts.degraded();
    f.body_max_us = static_cast<double>(loop.body_time().max_ns()) / 1000.0;
    if (check.finished && rt::alloc_counting_active())
        f.loop_allocations = static_cast<long>((check.allocs1 - check.allocs0).allocations());
    if (check.finished && check.faults0 >= 0) f.loop_minor_faults = check.faults1 - check.faults0;

    const bool aborted = stop.load();
    if (!o.quiet) {
        std::printf("rtjitter: period %lld us, cpu %d, %s, load %d, %.1f s%s; memory %s, cpu_dma_latency %s\n",
                    static_cast<long long>(o.period_us), o.cpu,
                    st.best_effort ? "SCHED_OTHER (best-effort)" : ("SCHED_FIFO prio " + std::to_string(o.prio)).c_str(),
                    o.load, o.duration_s, aborted ? " (stopped early by a signal)" : "",
                    rts.memory_locked() ? "locked" : "NOT locked", rts.dma_latency_held() ? "held at 0" : "not held");
    }
    print_table(stdout, f);
    if (!o.quiet) {
        std::printf("loop thread over cycles 0..%llu: %s allocations, %s minor page faults; body max %.1f us; missed periods %llu\n",
                    static_cast<unsigned long long>(st.cycles ? st.cycles - 1 : 0),
                    f.loop_allocations >= 0 ? std::to_string(f.loop_allocations).c_str() : "n/a (counting off)",
                    f.loop_minor_faults >= 0 ? std::to_string(f.loop_minor_faults).c_str() : "n/a",
                    f.body_max_us, static_cast<unsigned long long>(st.missed_periods));
    }
    std::fflush(stdout);

    int rc = 0;
    const char* note = f.best_effort ? "rtjitter best-effort (no SCHED_FIFO or no mlockall)" : nullptr;
    if (!o.histfile.empty() && !loop.latency().write_histfile(o.histfile.c_str(), note)) {
        std::fprintf(stderr, "rtjitter: cannot write --histfile %s\n", o.histfile.c_str());
        rc = 1;
    }
    if (!o.json.empty()) {
        std::FILE* jf = std::fopen(o.json.c_str(), "w");
        const std::string js = to_json(f, o.period_us, o.cpu, o.prio, o.load, o.duration_s);
        const bool written = jf && std::fputs(js.c_str(), jf) >= 0;
        if (!jf || std::fclose(jf) != 0 || !written) {  // closed even when fputs failed
            std::fprintf(stderr, "rtjitter: cannot write --json %s\n", o.json.c_str());
            rc = 1;
        }
    }
    return rc;
}
