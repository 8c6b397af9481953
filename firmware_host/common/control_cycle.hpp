#pragma once
// One tick of rtdyna's control thread, and the episode state machine it drives.
//
// Every tick (the base tick, = the control step unless --tick-us is smaller):
//   poll the board driver (drains the bus)  ->  newest state  ->  watchdog  ->  safety limits
// and on the first tick of every control step (by the deadlines, so overruns do not stretch the
// steps), when the watchdog is Running:
//   reward + termination (the task's)  ->  SARSA(lambda) update + epsilon-greedy action on the
//   shared weight table  ->  command  ->  transition to the model thread (SPSC ring, through the
//   agent's experience sink)  ->  log record to the logger (SPSC ring)
// Between episodes the rig is brought back to the task's start state: a virtual board by its
// reset frame, a real rig by a bounded PD reset controller (or by waiting for it to settle),
// each with a timeout.
//
// THREAD: everything after construction is called by the control thread only: noexcept, no
// allocation, no lock, no system call but the bus I/O inside the driver and the clock (vDSO).
#include <atomic>
#include <cstdint>

#include "boards/board.hpp"
#include "firmware_host/common/logger.hpp"
#include "firmware_host/common/run_config.hpp"
#include "firmware_host/common/safety.hpp"
#include "firmware_host/common/watchdog.hpp"
#include "hal/can_bus.hpp"
#include "learner/agent.hpp"
#include "learner/problem.hpp"
#include "rt/alloc_guard.hpp"
#include "rt/latency_histogram.hpp"
#include "rt/periodic_loop.hpp"
#include "rt/rng.hpp"
#include "rt/seqlock.hpp"

namespace rtdyna::fw {

// What the cycle needs, all owned by the caller and outliving it.
struct CycleDeps {
    boards::BoardDriver* driver = nullptr;
    const hal::CanBus* bus = nullptr;           // for bus-off (may be null: serial rigs)
    learner::Agent* agent = nullptr;            // SARSA(lambda) (the control half of DYNA)
    const learner::Problem* problem = nullptr;
    const learner::Environment* env = nullptr;  // the task's reward, termination, start states
    Logger* logger = nullptr;                   // may be null
    const std::atomic<bool>* stop = nullptr;    // external stop request (signals), may be null
    std::atomic<bool>* zeroed = nullptr;        // set once the motors were zeroed at the stop
    // Planning updates so far (relaxed atomic read, any thread), for the per-episode K.
    uint64_t (*planning_updates)(const void* ctx) noexcept = nullptr;
    const void* planning_ctx = nullptr;
    bool virtual_reset = true;                  // the board accepts request_reset
};

struct CycleParams {
    int ticks_per_step = 1;         // act every n-th tick
    int64_t tick_ns = 30'000'000;
    // Wall time from the first tick's deadline, 0: until stopped. Time, not a tick count: the
    // loop skips the deadlines of an overrun, so a count of ticks would run late by the overruns.
    int64_t duration_ns = 0;
    int steps_per_trial = 100;      // trial_s / control_step_s (a time-out, not terminal)
    int test_every = 1;             // a test trial after every N learning trials
    double limit_penalty = 0.0;     // NaN: a limit hit ends the episode as a time-out
    LimitsConfig limits;
    ResetConfig reset;
    WatchdogParams watchdog;
    uint64_t reset_retry_ticks = 10; // re-send the reset request this often while waiting
};

enum class CyclePhase : uint8_t { Starting, Resetting, Episode, Stopped };
enum class StopReason : uint8_t { None, Duration, Signal, WatchdogGaveUp, ResetTimeout, MaxTicks };
const char* to_string(StopReason r) noexcept;

// Counters other threads may read while the loop runs (relaxed atomics, one writer).
struct CycleCounters {
    std::atomic<uint64_t> ticks{0};
    std::atomic<uint64_t> steps{0};           // control steps acted
    std::atomic<uint64_t> episodes{0};        // finished episodes (learning + test)
    std::atomic<uint64_t> test_trials{0};
    std::atomic<uint64_t> limit_hits{0};
    std::atomic<uint64_t> fault_ticks{0};     // ticks with a zero command forced by the watchdog
    std::atomic<uint64_t> zero_commands{0};   // ticks that sent a zero command (any reason)
    std::atomic<uint64_t> resets{0};
    std::atomic<uint64_t> log_drops{0};
    std::atomic<double> last_test_return{0.0};
    std::atomic<bool> have_test{false};
};

class ControlCycle {
public:
    // Setup (allocates the wake-to-command histogram).
    ControlCycle(const CycleDeps& deps, const CycleParams& params, uint64_t seed);

    // THREAD: control. One tick. False: the loop must stop (stop_reason() says why).
    bool tick(const rt::CycleInfo& c) noexcept;

    // THREAD: control, or any thread after the loop joined.
    CyclePhase phase() const noexcept { return phase_; }
    StopReason stop_reason() const noexcept { return stop_reason_; }
    WatchdogFault fault() const noexcept { return watchdog_.last_fault(); }
    const Watchdog& watchdog() const noexcept { return watchdog_; }
    const rt::LatencyHistogram& wake_to_cmd() const noexcept { return wake_to_cmd_; }
    const CycleCounters& counters() const noexcept { return counters_; }
    // The command sent last (physical units), control thread's view.
    const double* last_command() const noexcept { return u_; }
    uint32_t episode() const noexcept { return episode_; }
    rt::Rng& rng() noexcept { return rng_; }
    // Any thread: the control RNG's state as of the last episode end (for checkpoints).
    rt::Rng::State rng_snapshot() const noexcept { return rng_snapshot_.load(); }
    // Allocations and minor faults of the control thread between its first and its last tick
    // (measured there: two getrusage calls per run, the only system calls outside bus I/O).
    uint64_t rt_allocations() const noexcept { return rt_allocs_; }
    long rt_minor_faults() const noexcept { return rt_faults_; }
    bool measured() const noexcept { return measured_; }
    // Elapsed time of the run so far (from the first tick), control thread's view.
    int64_t elapsed_ns() const noexcept { return elapsed_ns_.load(std::memory_order_relaxed); }

private:
    void act(const rt::CycleInfo& c, const boards::BoardState& st) noexcept;
    void begin_reset() noexcept;
    void reset_tick(const boards::BoardState& st, bool fresh) noexcept;
    void end_episode(EpisodeEnd how, const learner::StateVec& s, double last_r) noexcept;
    void send_zero() noexcept;
    void send_action(int a) noexcept;
    void to_state(const boards::BoardState& st, learner::StateVec& s) const noexcept;
    void event(EventKind k, const char* text, int32_t code = 0, int32_t index = -1, double value = 0.0) noexcept;
    void finish(StopReason why) noexcept;
    void log_cycle(const rt::CycleInfo& c, const boards::BoardState& st, int8_t action, double reward) noexcept;

    CycleDeps d_;
    CycleParams p_;
    Watchdog watchdog_;
    rt::Rng rng_;
    rt::Seqlock<rt::Rng::State> rng_snapshot_;
    rt::LatencyHistogram wake_to_cmd_;
    CycleCounters counters_;

    CyclePhase phase_ = CyclePhase::Starting;
    StopReason stop_reason_ = StopReason::None;
    int64_t t0_ns_ = -1;
    std::atomic<int64_t> elapsed_ns_{0};
    int64_t wake_ns_ = 0;
    int64_t cmd_ns_ = 0;            // when the command of this tick was sent (0: none)
    uint64_t tick_ = 0;
    int64_t step_ns_ = 0;           // tick_ns * ticks_per_step
    int64_t last_step_index_ = -1;  // control step (from the first deadline) of the last acting tick
    uint8_t flags_ = 0;

    // Episode
    uint32_t episode_ = 0;          // number of the current / next episode
    uint32_t learning_since_test_ = 0;
    bool test_ = false;
    int steps_ = 0;
    double return_ = 0.0;
    double episode_t0_s_ = 0.0;
    uint64_t planning_at_start_ = 0;
    learner::StateVec s_{};
    int a_ = 0;
    bool started_ = false;          // begin_episode called for the current episode
    // A new state arrived since the last acting tick: with a base tick faster than the control
    // step (--tick-us) the state of a step usually arrives on a tick that does not act.
    bool fresh_since_step_ = false;
    bool limit_pending_ = false;    // a limit was hit on a non-acting tick
    double u_[learner::kMaxActionDim] = {};

    // Reset
    learner::StateVec target_{};
    uint64_t reset_ticks_ = 0;
    uint64_t reset_timeout_ticks_ = 0;
    int settled_ = 0;

    // Real-time proof
    bool measured_ = false;
    rt::AllocStats alloc0_{};
    long faults0_ = 0;
    uint64_t rt_allocs_ = 0;
    long rt_faults_ = 0;
};

}  // namespace rtdyna::fw
