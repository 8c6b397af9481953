// rtdyna end to end: the real threads (SCHED_FIFO control loop where permitted, DYNA planner,
// model thread, logger, virtual pendulum board) on the in-process loopback bus; and LLFQI
// (evaluator and rebuild threads) as the acting agent.
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>
#include <vector>

#include "controller_fixture.hpp"
#include "firmware_host/common/checkpoint.hpp"
#include "firmware_host/common/controller.hpp"
#include "firmware_host/common/controller_signals.hpp"
#include "firmware_host/common/run_config.hpp"

#include <CppUTest/TestHarness.h>

using namespace rtdyna;
using namespace rtdyna::fw;

using namespace rtdyna::fw::testing;

namespace {
Config base(const std::string& dir) { return small_run("pendulum", "loopback", dir); }
}  // namespace

TEST_GROUP(Controller) {
    std::string dir;
    void setup() override { dir = temp_dir(); }
    void teardown() override { remove_dir(dir); }
};

TEST(Controller, the_control_thread_allocates_and_faults_nothing_over_10000_cycles) {
    Config c = base(dir);
    c.run.control_step_s = 0.002;  // act every 10th tick of 200 us
    c.run.tick_us = 200;
    c.run.duration_s = 2.5;        // 12 500 ticks: 10 000 cycles even if overruns skip 2 500
    // 50 ms without a state (the board sends one per ms). Not 10 ms: this VM's host stalls a vCPU
    // for up to ~10 ms (the control loop's own wake-up latency reaches 9.8 ms), and a 10 ms
    // window tripped in 3 of 12 runs, SARSA alone as often as DYNA. A trip here is the watchdog
    // doing its job, not the control path failing; the stall tests exercise the short windows.
    c.watchdog.stale_cycles = 250;
    c.watchdog.recovery_timeout_s = 0;
    ControllerHooks h = quiet();
    // As rtdyna runs: memory locked (mlockall, then for the rest of this test process), so that
    // the kernel's own page work (THP collapse, NUMA hinting, reclaim) cannot fault the thread.
    h.lock_memory = true;
    h.write_cycles = false;
    h.rig.state_period_ns = 1'000'000;
    RunSummary s;
    LONGS_EQUAL(0, run_controller(c, h, &s));
    CHECK(s.cycles >= 10000);
    STRCMP_EQUAL("duration reached", s.exit_reason.c_str());
    // The whole path ran, not just the safe idle: trials of 1500 acting steps (3 s at 2 ms)
    // were learned from, commands were sent and the planner updated the table.
    const std::string why = slurp(dir + "/events.log") + slurp(dir + "/summary.json");
    CHECK_TEXT(s.wake_to_cmd_max_us > 0, ("no action was ever commanded: " + why).c_str());
    if (!kSanitizerBuild) CHECK_TEXT(s.updates_per_s > 0, why.c_str());  // too slow in 2 s under TSan
    LONGS_EQUAL_TEXT(0, s.watchdog_trips, why.c_str());
    LONGS_EQUAL(0, s.rt_allocations);
    if (!kSanitizerBuild) LONGS_EQUAL(0, s.rt_minor_faults);
}

TEST(Controller, learning_progresses_beyond_what_a_random_policy_reaches) {
    // Real time, the paper's 30 ms step: learn, test, three times (19 s). Two pairs would do on a
    // quiet machine; on a loaded one a learning trial can end early in a fault, and the third
    // pair keeps two full trials to learn from.
    Config c = base(dir);
    c.run.duration_s = 19.0;
    ControllerHooks h = quiet();
    RunSummary s;
    LONGS_EQUAL(0, run_controller(c, h, &s));
    CHECK(s.test_trials >= 2);
    // Hanging still (and any random policy, which cannot pump energy in): about -4900 per 3 s
    // trial. A swing-up learned from a few trials of experience gets far above that.
    std::ifstream eps(dir + "/episodes.csv");
    std::string line;
    double best = -1e9;
    int tests = 0;
    while (std::getline(eps, line)) {
        if (line.find(",test,") == std::string::npos || line.find("timeout") == std::string::npos) continue;
        double ret = 0;
        std::sscanf(line.c_str(), "%*u,test,%*f,%*f,%lf", &ret);
        best = std::max(best, ret);
        ++tests;
    }
    CHECK(tests >= 2);
    if (!kSanitizerBuild) CHECK_TEXT(best > -2500.0, slurp(dir + "/episodes.csv").c_str());
}

TEST(Controller, model_from_tests_all_puts_a_test_trials_experience_into_the_model) {
    // Real time, the paper's 30 ms step: learn 3 s, test 3 s, learn again until 7.5 s.
    Config c = base(dir);
    c.run.duration_s = 7.5;
    c.learner.model_from_tests = learner::TestTrialData::all;
    ControllerHooks h = quiet();
    LONGS_EQUAL(0, run_controller(c, h, nullptr));
    Checkpoint ck;
    const CheckpointResult r = read_checkpoint(dir + "/checkpoint.bin", ck);
    CHECK_TEXT(r.ok(), r.message.c_str());
    // A trial of n steps acts n cycles and stores n transitions (the one cut by the end of the
    // run, logged "stopped", one cycle more).
    std::ifstream eps(dir + "/episodes.csv");
    std::string line;
    uint64_t logged = 0, tests = 0, test_steps = 0;
    std::getline(eps, line);  // header
    while (std::getline(eps, line)) {
        char k[16] = {};
        unsigned steps = 0;
        if (std::sscanf(line.c_str(), "%*u,%15[^,],%*f,%*f,%*f,%u", k, &steps) != 2) continue;
        ++logged;
        if (std::string(k) == "test") ++tests, test_steps += steps;
    }
    const std::string why = slurp(dir + "/episodes.csv");
    CHECK_TEXT(tests >= 1 && test_steps > 0, why.c_str());
    // Learning trials alone (the default, none) store at most cycles - test_steps transitions
    // and logged - tests start states.
    const uint64_t learning_steps = ck.meta.cycles - test_steps;
    CHECK_TEXT(ck.transitions.size() > learning_steps + test_steps / 2, why.c_str());
    CHECK_TEXT(ck.starts.size() >= logged, why.c_str());
}

TEST(Controller, sigint_zeroes_writes_a_checkpoint_and_exits_0) {
    const pid_t pid = fork();
    if (pid == 0) {
        StopSignals& sig = StopSignals::install();
        Config c = base(dir);
        c.run.duration_s = 0;  // until the signal
        ControllerHooks h = quiet();
        h.stop = &sig.stop_flag();
        h.zeroed = sig.zeroed_flag();
        _exit(run_controller(c, h));
    }
    const timespec t{2, 0};
    nanosleep(&t, nullptr);
    kill(pid, SIGINT);
    int status = 0;
    for (int i = 0; i < 1500 && waitpid(pid, &status, WNOHANG) == 0; ++i) {
        const timespec ms{0, 10'000'000};
        nanosleep(&ms, nullptr);
    }
    if (!WIFEXITED(status)) {
        kill(pid, SIGKILL);
        waitpid(pid, &status, 0);
        FAIL("rtdyna did not exit after SIGINT");
    }
    LONGS_EQUAL(0, WEXITSTATUS(status));
    Checkpoint ck;
    const CheckpointResult r = read_checkpoint(dir + "/checkpoint.bin", ck);
    CHECK_TEXT(r.ok(), r.message.c_str());
    STRCMP_EQUAL("pendulum", ck.meta.board.c_str());
    CHECK(ck.meta.cycles > 10);
    CHECK(slurp(dir + "/events.log").find("stop signal") != std::string::npos);
    CHECK(slurp(dir + "/summary.json").find("\"exit_reason\": \"signal\"") != std::string::npos);
}

TEST(Controller, resumes_from_its_checkpoint_and_refuses_bad_ones_without_touching_them) {
    Config c = base(dir + "/a");
    c.run.duration_s = 1.0;
    ControllerHooks h = quiet();
    RunSummary s1;
    LONGS_EQUAL(0, run_controller(c, h, &s1));
    const std::string ck1 = dir + "/a/checkpoint.bin";
    Checkpoint first;
    CHECK(read_checkpoint(ck1, first).ok());

    // Resume: continues (metadata accumulates) into another folder.
    Config r = base(dir + "/b");
    r.run.duration_s = 1.0;
    r.run.resume = ck1;
    LONGS_EQUAL(0, run_controller(r, h, nullptr));
    Checkpoint second;
    CHECK(read_checkpoint(dir + "/b/checkpoint.bin", second).ok());
    CHECK(second.meta.cycles > first.meta.cycles);
    CHECK(second.meta.elapsed_s > first.meta.elapsed_s);
    // The control thread's random state and the planner's, in both.
    LONGS_EQUAL(2, first.rngs.size());
    LONGS_EQUAL(2, second.rngs.size());

    // Another board's checkpoint: refused (exit 2), file untouched, nothing written.
    Checkpoint other = first;
    other.meta.board = "twolink";
    const std::string bad = dir + "/other.bin";
    CHECK(write_checkpoint(bad, other).ok());
    const std::string before = slurp(bad);
    Config rb = base(dir + "/c");
    rb.run.duration_s = 1.0;
    rb.run.resume = bad;
    LONGS_EQUAL(2, run_controller(rb, h, nullptr));
    CHECK(slurp(bad) == before);
    CHECK(slurp(dir + "/c/checkpoint.bin").empty());

    // Another table size: refused.
    Config rt2 = base(dir + "/c");
    rt2.run.table_bits = 17;
    rt2.run.resume = ck1;
    LONGS_EQUAL(2, run_controller(rt2, h, nullptr));

    // A corrupted checkpoint: refused, untouched.
    std::string bytes = slurp(ck1);
    bytes[bytes.size() / 3] ^= 0x55;
    const std::string corrupt = dir + "/corrupt.bin";
    std::ofstream(corrupt, std::ios::binary) << bytes;
    Config rc = base(dir + "/c");
    rc.run.resume = corrupt;
    LONGS_EQUAL(2, run_controller(rc, h, nullptr));
    CHECK(slurp(corrupt) == bytes);
}

TEST(Controller, runs_over_slcan_on_a_pty_with_the_virtual_board_as_the_adapter) {
    Config c = base(dir);
    c.run.bus = "slcan:pty,nowait";
    c.run.duration_s = 4.0;
    ControllerHooks h = quiet();
    c.run.virtual_board = true;
    RunSummary s;
    LONGS_EQUAL(0, run_controller(c, h, &s));
    CHECK_TEXT(s.episodes >= 1, (slurp(dir + "/events.log") + slurp(dir + "/summary.json")).c_str());  // a full trial over the line
    CHECK(s.cycles >= 100);
    LONGS_EQUAL(0, s.rt_allocations);
}

TEST(Controller, llfqi_acts_for_4000_cycles_with_a_control_thread_that_allocates_and_faults_nothing) {
    // LLFQI as the acting agent: kNN queries and appends on the control thread, evaluators and
    // kd-tree rebuilds on the other cores. At a 1 ms step (33 times the paper's rate) the run
    // gathers about 4000 samples, so the rebuild thread publishes new trees while the loop runs
    // (the first tree, then one per second of experience). One tick per step, with a state from
    // the board every 0.5 ms: the agent acts on (nearly) every cycle.
    Config c = base(dir);
    c.run.algo = Algo::Llfqi;
    c.run.control_step_s = 0.001;
    c.run.duration_s = 4.0;
    c.watchdog.stale_cycles = 50;
    c.watchdog.recovery_timeout_s = 0;
    ControllerHooks h = quiet();
    h.write_cycles = false;
    h.rig.state_period_ns = 500'000;
    RunSummary s;
    LONGS_EQUAL(0, run_controller(c, h, &s));
    const std::string summary = slurp(dir + "/summary.json");
    STRCMP_EQUAL("duration reached", s.exit_reason.c_str());
    // Every deadline of the 4 s is a cycle or a period the loop skipped after an overrun (the run
    // ends on time: at the first cycle at or past its last deadline).
    CHECK(s.cycles <= 4000);
    CHECK_TEXT(s.cycles + s.missed_periods >= 4000, summary.c_str());
    STRCMP_EQUAL("llfqi", s.algo.c_str());
    LONGS_EQUAL(0, s.rt_allocations);
    if (!kSanitizerBuild) LONGS_EQUAL(0, s.rt_minor_faults);
    CHECK_TEXT(s.episodes >= 1, summary.c_str());       // a full 3 s trial acted by LLFQI
    CHECK_TEXT(s.updates_per_s > 0, summary.c_str());   // the evaluators refreshed targets
    CHECK_TEXT(s.k_per_step > 0, summary.c_str());
    CHECK(summary.find("\"algo\": \"llfqi\"") != std::string::npos);
}

namespace {
// LLFQI at a 1 ms step with a state every 0.5 ms, as in the 4000-cycle test: it acts (and so
// gathers a sample) on nearly every cycle, about 1000 samples per second of learning trials.
Config llfqi_run(const std::string& dir, double seconds) {
    Config c = base(dir);
    c.run.algo = Algo::Llfqi;
    c.run.control_step_s = 0.001;
    c.run.duration_s = seconds;
    c.watchdog.stale_cycles = 50;
    c.watchdog.recovery_timeout_s = 0;
    return c;
}
ControllerHooks llfqi_hooks() {
    ControllerHooks h = quiet();
    h.write_cycles = false;
    h.rig.state_period_ns = 500'000;
    return h;
}
}  // namespace

TEST(Controller, llfqi_checkpoints_its_samples_and_targets_and_a_resumed_run_continues_from_them) {
    Config c = llfqi_run(dir + "/a", 1.5);
    c.run.checkpoint_every_s = 0.4;
    ControllerHooks h = llfqi_hooks();
    // A periodic checkpoint, read while the loop still runs (the loop lasts at least 1.5 s of
    // wall time; the ones at 0.4 s and 0.8 s are written by then).
    std::size_t periodic = 0;
    bool periodic_ok = false;
    h.while_running = [&](Rig&, double el) {
        if (el < 1.0 || periodic_ok) return;
        Checkpoint p;
        periodic_ok = read_checkpoint(dir + "/a/checkpoint.bin", p).ok();
        periodic = p.transitions.size();
    };
    RunSummary s1;
    LONGS_EQUAL(0, run_controller(c, h, &s1));
    CHECK(periodic_ok);
    Checkpoint first;
    const CheckpointResult r1 = read_checkpoint(dir + "/a/checkpoint.bin", first);
    CHECK_TEXT(r1.ok(), r1.message.c_str());
    STRCMP_EQUAL("llfqi", first.meta.algo.c_str());
    LONGS_EQUAL(0, first.meta.table_size);  // LLFQI has no weight table
    CHECK(first.targets.has_value());
    LONGS_EQUAL(first.transitions.size(), first.targets->size());
    CHECK_TEXT(first.transitions.size() > 500, std::to_string(first.transitions.size()).c_str());
    CHECK(periodic > 0 && periodic <= first.transitions.size());  // a prefix of the final one
    // The evaluators moved targets away from their initial 0 and within the reward range's
    // discounted bounds (pendulum rewards are <= 0).
    std::size_t moved = 0;
    for (float v : *first.targets) {
        CHECK(v <= 0.0f);
        moved += v != 0.0f;
    }
    CHECK(moved > first.targets->size() / 2);
    CHECK(first.meta.planning_updates > 0);  // evaluator updates

    // Resume into another folder: the samples continue where the first run ended.
    Config r = llfqi_run(dir + "/b", 1.0);
    r.run.resume = dir + "/a/checkpoint.bin";
    RunSummary s2;
    LONGS_EQUAL(0, run_controller(r, llfqi_hooks(), &s2));
    LONGS_EQUAL(0, s2.rt_allocations);
    Checkpoint second;
    const CheckpointResult r2 = read_checkpoint(dir + "/b/checkpoint.bin", second);
    CHECK_TEXT(r2.ok(), r2.message.c_str());
    const std::size_t n1 = first.transitions.size();
    CHECK_TEXT(second.transitions.size() > n1, (std::to_string(second.transitions.size()) + " vs " + std::to_string(n1)).c_str());
    LONGS_EQUAL(second.transitions.size(), second.targets->size());
    for (std::size_t i = 0; i < n1; ++i) {
        CHECK(second.transitions[i].s == first.transitions[i].s);
        CHECK(second.transitions[i].s_next == first.transitions[i].s_next);
        LONGS_EQUAL(first.transitions[i].a, second.transitions[i].a);
    }
    CHECK(second.meta.cycles > first.meta.cycles);
    CHECK(second.meta.episodes >= first.meta.episodes);
    CHECK(second.meta.planning_updates > first.meta.planning_updates);
}

TEST(Controller, llfqi_refuses_a_dyna_checkpoint_and_dyna_an_llfqi_one_by_name_leaving_them_untouched) {
    Config c = base(dir + "/a");
    c.run.duration_s = 1.0;
    ControllerHooks h = quiet();
    LONGS_EQUAL(0, run_controller(c, h, nullptr));  // a DYNA checkpoint
    const std::string ck = dir + "/a/checkpoint.bin";
    const std::string before = slurp(ck);
    CHECK(!before.empty());

    char buf[512] = {};
    std::FILE* err = fmemopen(buf, sizeof buf - 1, "w");
    h.err = err;
    Config r = llfqi_run(dir + "/b", 1.0);
    r.run.resume = ck;
    LONGS_EQUAL(2, run_controller(r, h, nullptr));
    std::fclose(err);
    CHECK_TEXT(std::string(buf).find("AlgoMismatch") != std::string::npos, buf);
    CHECK(slurp(ck) == before);
    CHECK(slurp(dir + "/b/checkpoint.bin").empty());

    // The reverse: an llfqi checkpoint of the same board and task given to a DYNA run.
    Checkpoint l;
    CHECK(read_checkpoint(ck, l).ok());
    l.meta.algo = "llfqi";
    l.meta.table_size = 0;
    l.weights.clear();
    l.targets.emplace(l.transitions.size(), -1.0f);
    const std::string lck = dir + "/llfqi.bin";
    CHECK(write_checkpoint(lck, l).ok());
    const std::string lbefore = slurp(lck);
    char buf2[512] = {};
    err = fmemopen(buf2, sizeof buf2 - 1, "w");
    h.err = err;
    Config d = base(dir + "/c");
    d.run.duration_s = 1.0;
    d.run.resume = lck;
    LONGS_EQUAL(2, run_controller(d, h, nullptr));
    std::fclose(err);
    CHECK_TEXT(std::string(buf2).find("AlgoMismatch") != std::string::npos, buf2);
    CHECK(slurp(lck) == lbefore);
    CHECK(slurp(dir + "/c/checkpoint.bin").empty());
}
