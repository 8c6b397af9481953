#pragma once
// The periodic real-time loop: one thread, SCHED_FIFO at a given priority, pinned to one CPU,
// created with explicit scheduling attributes on a fixed stack that is mapped and prefaulted
// before the thread starts.
//
// Timing: absolute deadlines, clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME) on next += period,
// so errors never accumulate. When a cycle ends after the following deadline it is an overrun:
// the deadlines already passed are counted as missed periods and skipped (the loop never runs
// catch-up cycles back to back). Each cycle's wake-up latency (wake - deadline) and body time
// (body return - wake) go into preallocated histograms.
//
// Stopping: request_stop() (any thread, or a signal handler: it is one lock-free atomic store),
// an external flag (PeriodicConfig::stop_flag, e.g. install_stop_signals()), max_cycles, or the
// body returning false. The loop checks after every wake-up, so it stops within one period.
//
// Process-wide locking (mlockall, /dev/cpu_dma_latency) is RealtimeSetup's job, not the loop's.
#include <pthread.h>

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <new>
#include <type_traits>
#include <utility>

#include "rt/latency_histogram.hpp"
#include "rt/realtime_setup.hpp"

namespace rtdyna::rt {

// What the body learns about the cycle it runs in. Times are CLOCK_MONOTONIC nanoseconds.
struct CycleInfo {
    uint64_t cycle;       // 0, 1, 2, ... (cycles run, not deadlines: skipped deadlines have no cycle)
    int64_t deadline_ns;  // the deadline this cycle woke for
    int64_t wake_ns;      // when the thread observed it was awake
    int64_t latency_ns;   // wake_ns - deadline_ns
};

struct PeriodicConfig {
    int64_t period_ns = 1'000'000;
    int cpu = -1;                 // -1: not pinned
    int priority = 80;            // SCHED_FIFO priority
    bool best_effort = false;     // SCHED_FIFO denied: run SCHED_OTHER instead of failing
    std::size_t stack_bytes = 256 * 1024;
    std::size_t histogram_bound_us = 10000;  // 1 µs buckets up to this, then overflow
    uint64_t max_cycles = 0;      // 0: until stopped
    const std::atomic<bool>* stop_flag = nullptr;  // optional external stop (e.g. a signal flag)
    const char* thread_name = "rt-loop";           // at most 15 characters are kept
};

struct LoopStats {
    uint64_t cycles = 0;          // cycles whose body ran
    uint64_t overruns = 0;        // cycles that ended past the next deadline
    uint64_t missed_periods = 0;  // deadlines skipped because of overruns
    bool best_effort = false;     // ran without SCHED_FIFO
    bool running = false;
};

class PeriodicLoop {
public:
    // Setup time: maps and prefaults the stack, allocates the histograms. Does not start a thread.
    explicit PeriodicLoop(const PeriodicConfig& cfg);
    ~PeriodicLoop();  // stops and joins
    PeriodicLoop(const PeriodicLoop&) = delete;
    PeriodicLoop& operator=(const PeriodicLoop&) = delete;

    // Setup thread. Starts the loop with `body`, a callable `bool(const CycleInfo&) noexcept`
    // (return false to stop), copied into inline storage. The body runs on the loop thread and must
    // follow the real-time rules (no allocation, no lock, no system call but bus I/O).
    // Returns ok, or why the thread could not start. With best_effort, a SCHED_FIFO refusal starts
    // the thread with the default policy instead and stats().best_effort is set.
    template <class F>
    RtError start(F&& body) {
        using Fn = std::decay_t<F>;
        static_assert(std::is_nothrow_invocable_r_v<bool, Fn&, const CycleInfo&>,
                      "the loop body must be callable as bool(const CycleInfo&) noexcept");
        static_assert(sizeof(Fn) <= kBodyBytes && alignof(Fn) <= alignof(std::max_align_t),
                      "the loop body is too large for the inline storage: capture by reference");
        if (running()) return RtError::already_running;
        join();  // a previous run that ended by itself
        destroy_body();
        ::new (static_cast<void*>(body_storage_)) Fn(std::forward<F>(body));
        call_ = [](void* p, const CycleInfo& c) noexcept -> bool { return (*static_cast<Fn*>(p))(c); };
        destroy_ = [](void* p) noexcept { static_cast<Fn*>(p)->~Fn(); };
        return launch();
    }

    // Any thread, or a signal handler (async-signal-safe).
    void request_stop() noexcept { stop_.store(true, std::memory_order_relaxed); }
    // Any thread but the loop's: waits for the loop thread to end. Idempotent.
    void join() noexcept;
    bool running() const noexcept { return running_.load(std::memory_order_acquire); }

    // Counters may be read while running (relaxed snapshots); histograms only after join().
    LoopStats stats() const noexcept;
    const LatencyHistogram& latency() const noexcept { return latency_; }
    const LatencyHistogram& body_time() const noexcept { return body_; }
    const PeriodicConfig& config() const noexcept { return cfg_; }
    // Clears counters and histograms (not while running).
    void reset_stats() noexcept;

private:
    static constexpr std::size_t kBodyBytes = 256;
    static void* entry(void* self) noexcept;
    void run() noexcept;
    RtError launch();
    void destroy_body() noexcept;

    PeriodicConfig cfg_;
    LatencyHistogram latency_;
    LatencyHistogram body_;
    void* stack_map_ = nullptr;  // includes a guard page at the bottom
    std::size_t stack_map_bytes_ = 0;
    bool stack_ok_ = false;
    pthread_t thread_{};
    bool joinable_ = false;
    std::atomic<bool> stop_{false};
    std::atomic<bool> running_{false};
    std::atomic<uint64_t> cycles_{0};
    std::atomic<uint64_t> overruns_{0};
    std::atomic<uint64_t> missed_{0};
    bool best_effort_ = false;
    bool (*call_)(void*, const CycleInfo&) noexcept = nullptr;
    void (*destroy_)(void*) noexcept = nullptr;
    alignas(std::max_align_t) unsigned char body_storage_[kBodyBytes];
};

// CLOCK_MONOTONIC now, in nanoseconds (a vDSO call: no system call on x86-64).
int64_t monotonic_ns() noexcept;
// The calling thread's CPU time, in nanoseconds. A real system call: not for the control loop.
int64_t thread_cpu_ns() noexcept;

}  // namespace rtdyna::rt
