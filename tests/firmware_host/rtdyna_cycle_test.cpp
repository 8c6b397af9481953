// The control cycle against a virtual pendulum board on the loopback bus, driven synchronously
// (board ticks and control ticks interleaved on the test thread): exact, fast, and every
// watchdog path can be injected at a known tick.
#include <cmath>
#include <memory>
#include <string>

#include "boards/board_config.hpp"
#include "boards/rigproto/driver.hpp"
#include "boards/virtual/virtual_board.hpp"
#include "firmware_host/common/control_cycle.hpp"
#include "firmware_host/common/task_registry.hpp"
#include "hal/loopback_bus.hpp"
#include "learner/q_function.hpp"
#include "learner/sarsa_lambda.hpp"
#include "learner/transition_store.hpp"
#include "learner/weight_table.hpp"

#include <CppUTest/TestHarness.h>

using namespace rtdyna;
using namespace rtdyna::fw;

namespace {

constexpr int kBoardTicksPerTick = 5;  // 5 ms control tick, 1 ms board tick
constexpr uint32_t kStale = 3;

// A real rig's driver: the same board, but no simulation-only reset frame.
class NoResetDriver final : public boards::BoardDriver {
public:
    explicit NoResetDriver(boards::BoardDriver& d) : d_(d) {}
    const char* name() const noexcept override { return "no-reset"; }
    int state_dim() const noexcept override { return d_.state_dim(); }
    int action_dim() const noexcept override { return d_.action_dim(); }
    void poll(int64_t now) noexcept override { d_.poll(now); }
    bool latest(boards::BoardState& o) const noexcept override { return d_.latest(o); }
    void command(const double* u) noexcept override { d_.command(u); }
    void enable() noexcept override { d_.enable(); }
    void zero() noexcept override { d_.zero(); }
    void estop() noexcept override { d_.estop(); }
    bool request_reset(const double*) noexcept override { return false; }
    boards::Faults faults() const noexcept override { return d_.faults(); }
    const boards::DriverCounters& counters() const noexcept override { return d_.counters(); }

private:
    boards::BoardDriver& d_;
};

struct Bench {
    hal::LoopbackBus bus;
    std::unique_ptr<hal::LoopbackEndpoint> ctl, brd;
    boards::BoardConfig bc;
    std::unique_ptr<boards::VirtualBoard> vb;
    std::unique_ptr<boards::rigproto::Driver> drv;
    const TaskEntry* task = find_task("pendulum");
    learner::Problem problem;
    std::unique_ptr<learner::WeightTable> table;
    std::unique_ptr<learner::QFunction> q;
    std::unique_ptr<learner::SarsaLambda> sarsa;
    std::unique_ptr<ControlCycle> cycle;
    std::atomic<bool> stop{false}, zeroed{false};
    int64_t t = 0;
    uint64_t n = 0;
    bool running = true;

    std::unique_ptr<NoResetDriver> real;

    int board_ticks_per_tick = kBoardTicksPerTick;
    int64_t skipped_ns = 0;  // time of the deadlines an overrun skips, added before every tick

    // fast_tick: a 1 ms base tick acting every 5th (--tick-us), the board's state every 2 ms.
    explicit Bench(LimitsConfig limits = {}, bool exit_on_fault = false, bool real_rig = false,
                   ResetConfig reset = {}, bool fast_tick = false, int64_t duration_ns = 0) {
        problem = task->problem;
        problem.control_step_s = 0.005;
        CHECK(boards::default_board_config("pendulum", boards::Protocol::Rig, bc));
        bc.state_period_ns = fast_tick ? 2'000'000 : 1'000'000;
        bc.heartbeat_period_ns = 20'000'000;
        bc.heartbeat_timeout_ns = 100'000'000;
        ctl = bus.connect("ctl").release();
        brd = bus.connect("board").release();
        boards::VirtualConfig vc;
        vc.initial[0] = 3.14159;
        vb = std::make_unique<boards::VirtualBoard>(*task->plant, bc, vc);
        CHECK_EQUAL(std::string(""), vb->attach_can(*brd));
        drv = std::make_unique<boards::rigproto::Driver>(*ctl, bc);
        CHECK(drv->install_filters());
        table = std::make_unique<learner::WeightTable>(1u << 16);
        q = std::make_unique<learner::QFunction>(problem, *table);
        sarsa = std::make_unique<learner::SarsaLambda>(*q, learner::SarsaConfig::from(problem));
        CycleDeps d;
        d.driver = drv.get();
        if (real_rig) {
            real = std::make_unique<NoResetDriver>(*drv);
            d.driver = real.get();
        }
        d.bus = ctl.get();
        d.agent = sarsa.get();
        d.problem = &problem;
        d.env = task->env;
        d.stop = &stop;
        d.zeroed = &zeroed;
        CycleParams p;
        p.tick_ns = 5'000'000;
        p.steps_per_trial = 100;
        p.limits = limits;
        p.reset = reset;
        p.limit_penalty = std::nan("");
        p.duration_ns = duration_ns;
        p.watchdog.stale_ticks = kStale;
        p.watchdog.heartbeat_timeout_ns = 200'000'000;
        p.watchdog.recovery_ticks = 5;
        p.watchdog.exit_on_fault = exit_on_fault;
        if (fast_tick) {
            p.tick_ns = 1'000'000;
            p.ticks_per_step = 5;
            p.watchdog.stale_ticks = 5;
            board_ticks_per_tick = 1;
        }
        cycle = std::make_unique<ControlCycle>(d, p, 3);
    }
    void tick() {
        for (int k = 0; k < board_ticks_per_tick; ++k) {
            vb->tick();
            t += 1'000'000;
        }
        t += skipped_ns;
        rt::CycleInfo c{n++, t, t, 0};
        running = cycle->tick(c) && running;
    }
    void run(int ticks) {
        for (int i = 0; i < ticks && running; ++i) tick();
    }
    bool zero_sent() const { return cycle->last_command()[0] == 0.0; }
    // Ticks until the watchdog trips (or -1 after max).
    int ticks_to_trip(int max) {
        const uint64_t trips = cycle->watchdog().trips();
        for (int i = 1; i <= max; ++i) {
            tick();
            if (cycle->watchdog().trips() > trips || !running) return i;
        }
        return -1;
    }
    // Runs until an episode is under way with a non-zero command.
    void until_acting() {
        for (int i = 0; i < 400 && !(cycle->phase() == CyclePhase::Episode && !zero_sent()); ++i) tick();
        CHECK(cycle->phase() == CyclePhase::Episode);
        CHECK_FALSE(zero_sent());
    }
};

}  // namespace

TEST_GROUP(ControlCycle) {};

TEST(ControlCycle, starts_the_board_resets_it_and_runs_episodes) {
    Bench b;
    b.run(10);
    CHECK(b.cycle->watchdog().mode() == WatchdogMode::Running);  // enabled, recovered from boot
    b.run(250);
    CHECK(b.cycle->counters().episodes.load() >= 2);  // 100-step trials
    CHECK(b.cycle->counters().test_trials.load() >= 1);
    CHECK(b.cycle->counters().resets.load() >= 3);
    LONGS_EQUAL(0, b.cycle->watchdog().trips());
}

TEST(ControlCycle, a_base_tick_faster_than_the_state_period_learns_on_every_step) {
    // The state of a step arrives on one of its five ticks, seldom the acting one: the step must
    // still see it as new (and the watchdog recover from the boot on such a rhythm).
    Bench b({}, false, false, {}, true);
    b.run(2000);  // 400 steps: about 3 trials of 100 with their resets
    CHECK(b.cycle->watchdog().mode() == WatchdogMode::Running);
    CHECK(b.cycle->counters().episodes.load() >= 3);
    // Steps taken on a new state (learning and test trials; a held stale step counts none).
    const uint64_t steps = b.cycle->counters().steps.load();
    CHECK_TEXT(steps >= 340, std::to_string(steps).c_str());
    LONGS_EQUAL(0, b.cycle->watchdog().trips());
}

TEST(ControlCycle, a_reset_brings_the_virtual_board_back_to_the_start_state) {
    Bench b;
    b.run(10);
    b.until_acting();
    // Mid-episode the pendulum has moved; at the next episode start it hangs at rest again.
    const uint32_t ep = b.cycle->episode();
    while (b.cycle->episode() == ep) b.tick();
    for (int i = 0; i < 50 && b.cycle->phase() != CyclePhase::Episode; ++i) b.tick();
    const boards::BoardSnapshot s = b.vb->snapshot();
    DOUBLES_EQUAL(0.0, learner::wrap_angle(s.x[0] - 3.141592653589793), 0.06);
    DOUBLES_EQUAL(0.0, s.x[1], 0.3);
}

TEST(ControlCycle, a_stalled_board_gets_a_zero_command_within_the_stale_cycles) {
    Bench b;
    b.run(10);
    b.until_acting();
    b.vb->knobs().stall = true;
    const int k = b.ticks_to_trip(50);
    CHECK(k > 0);
    CHECK(k <= static_cast<int>(kStale) + 1);  // +1: the frames already in flight
    CHECK(b.cycle->fault() == WatchdogFault::StateStale);
    CHECK(b.zero_sent());
    b.run(20);
    CHECK(b.zero_sent());  // stays zeroed while faulted
    b.vb->knobs().stall = false;
    b.run(40);
    CHECK(b.cycle->watchdog().mode() == WatchdogMode::Running);
    LONGS_EQUAL(1, b.cycle->watchdog().recoveries());
}

TEST(ControlCycle, corrupt_frames_end_in_a_zero_command_within_the_stale_cycles) {
    Bench b;
    b.run(10);
    b.until_acting();
    b.vb->knobs().corrupt_fraction = 1.0;
    const int k = b.ticks_to_trip(50);
    CHECK(k > 0);
    CHECK(k <= static_cast<int>(kStale) + 1);
    CHECK(b.zero_sent());
    CHECK(b.drv->counters().decode_error_total() > 0);
    const WatchdogFault f = b.cycle->fault();
    CHECK(f == WatchdogFault::CorruptFrames || f == WatchdogFault::StateStale);
    b.vb->knobs().corrupt_fraction = 0.0;
    b.run(40);
    CHECK(b.cycle->watchdog().mode() == WatchdogMode::Running);
}

TEST(ControlCycle, bus_off_ends_in_a_zero_command_at_once) {
    Bench b;
    b.run(10);
    b.until_acting();
    b.bus.set_state(hal::BusState::BusOff);
    LONGS_EQUAL(1, b.ticks_to_trip(10));
    CHECK(b.cycle->fault() == WatchdogFault::BusOff);
    CHECK(b.zero_sent());
    b.bus.set_state(hal::BusState::ErrorActive);
    b.run(40);
    CHECK(b.cycle->watchdog().mode() == WatchdogMode::Running);
}

TEST(ControlCycle, a_plant_reboot_is_named_zeroed_and_recovered_by_enabling_again) {
    Bench b;
    b.run(10);
    b.until_acting();
    b.vb->knobs().reboot_requests.fetch_add(1);
    const int k = b.ticks_to_trip(50);
    CHECK(k > 0);
    CHECK(k <= static_cast<int>(kStale) + 1);
    CHECK(b.zero_sent());
    STRCMP_EQUAL("Rebooted", to_string(b.cycle->fault()));
    b.run(60);
    CHECK(b.cycle->watchdog().mode() == WatchdogMode::Running);
    b.until_acting();
    for (int k = 0; k < 2; ++k) b.vb->tick();  // the board applies the newest command
    CHECK(b.vb->snapshot().u[0] != 0.0);       // and drives again
}

TEST(ControlCycle, exits_on_a_fault_when_configured) {
    Bench b({}, true);
    b.run(10);
    b.until_acting();
    b.bus.set_state(hal::BusState::BusOff);
    b.tick();
    CHECK_FALSE(b.running);
    CHECK(b.cycle->stop_reason() == StopReason::WatchdogGaveUp);
    CHECK(b.zeroed.load());
}

TEST(ControlCycle, a_velocity_limit_zeroes_and_ends_the_episode) {
    LimitsConfig lim;
    lim.velocity_max = {2.0, kUnlimited, kUnlimited};
    Bench b(lim);
    b.run(10);
    const uint64_t ep0 = b.cycle->counters().episodes.load();
    for (int i = 0; i < 2000 && b.cycle->counters().limit_hits.load() == 0; ++i) b.tick();
    CHECK(b.cycle->counters().limit_hits.load() > 0);
    CHECK(b.zero_sent());
    CHECK(b.cycle->counters().episodes.load() > ep0);
    CHECK(b.cycle->phase() == CyclePhase::Resetting);
}

TEST(ControlCycle, a_stop_request_zeroes_and_disables_the_drive_first) {
    Bench b;
    b.run(10);
    b.until_acting();
    b.stop = true;
    b.tick();
    CHECK_FALSE(b.running);
    CHECK(b.zeroed.load());
    CHECK(b.cycle->stop_reason() == StopReason::Signal);
    for (int k = 0; k < 3; ++k) b.vb->tick();
    DOUBLES_EQUAL(0.0, b.vb->snapshot().u[0], 0.0);
}

TEST(ControlCycle, a_real_rig_is_brought_back_by_the_reset_controller) {
    Bench b({}, false, true);
    b.run(10);
    b.until_acting();
    const uint32_t ep = b.cycle->episode();
    while (b.cycle->episode() == ep) b.tick();  // the episode ends: the PD reset takes over
    CHECK(b.cycle->phase() == CyclePhase::Resetting);
    int ticks = 0;
    while (b.cycle->phase() == CyclePhase::Resetting && ticks < 1000 && b.running) {
        b.tick();
        ++ticks;
    }
    CHECK(b.running);
    CHECK(b.cycle->phase() == CyclePhase::Episode);  // settled at the start within the timeout
    const boards::BoardSnapshot s = b.vb->snapshot();
    DOUBLES_EQUAL(0.0, learner::wrap_angle(s.x[0] - 3.141592653589793), 0.1);
    DOUBLES_EQUAL(0.0, s.x[1], 0.2);
}

TEST(ControlCycle, a_rig_that_does_not_reach_the_start_stops_with_reset_timeout) {
    ResetConfig r;
    r.timeout_s = 0.5;
    r.settle_position = 0.0;  // unreachable
    r.settle_velocity = 0.0;
    Bench b({}, false, true, r);
    b.run(400);
    CHECK_FALSE(b.running);
    CHECK(b.cycle->stop_reason() == StopReason::ResetTimeout);
    CHECK(b.zeroed.load());
}

TEST(ControlCycle, the_duration_holds_in_wall_time_when_every_tick_overruns) {
    Bench on_time({}, false, false, {}, false, 1'000'000'000);
    on_time.run(1000);
    CHECK_FALSE(on_time.running);
    LONGS_EQUAL(200, on_time.n);  // 1 s of 5 ms ticks, the last one stopping the loop
    // The same 1 s, but each tick ends 45 ms late, so the loop skips 9 deadlines each time: the
    // run must end after 1 s (20 ticks), not after 200 ticks (10 s).
    Bench late({}, false, false, {}, false, 1'000'000'000);
    late.skipped_ns = 45'000'000;
    late.run(1000);
    CHECK_FALSE(late.running);
    CHECK(late.cycle->stop_reason() == StopReason::Duration);
    CHECK_TEXT(late.n <= 21, std::to_string(late.n).c_str());
}

TEST(ControlCycle, control_steps_keep_their_wall_time_when_deadlines_are_skipped) {
    // A 1 ms base tick acting every 5th: 1 s of wall time is 200 control steps.
    Bench on_time({}, false, false, {}, true);
    on_time.run(1000);
    // The same second when every tick overruns into the next deadline (2 ms between ticks, the
    // board's time advancing with the wall): the steps must still come every 5 ms, not every
    // 5 ticks (10 ms), so about as many of them are acted.
    Bench late({}, false, false, {}, true);
    late.board_ticks_per_tick = 2;
    late.run(500);
    CHECK(on_time.running && late.running);
    const double a = static_cast<double>(on_time.cycle->counters().steps.load());
    const double b = static_cast<double>(late.cycle->counters().steps.load());
    CHECK_TEXT(a > 150, std::to_string(a).c_str());
    CHECK_TEXT(b > 0.9 * a && b < 1.1 * a, (std::to_string(b) + " steps against " + std::to_string(a)).c_str());
}
