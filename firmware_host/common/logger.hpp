#pragma once
// The logger thread: the control thread pushes fixed-size records into an SPSC ring (one
// try_push per record, never blocks: a full ring drops the record and counts it); this thread
// writes them to CSV files, keeps the per-episode history for the summary, and prints a progress
// line every second.
//
// Files in the log folder:
//   cycles.csv    t_s,cycle,episode,test,x0..x5,action,u0,u1,reward,wake_latency_us,cycle_time_us,wake_to_cmd_us,flags
//   episodes.csv  episode,kind,t_start_s,t_end_s,return,steps,planning_updates,k_per_step,end
//   events.log    watchdog faults, recoveries, limit hits, resets, with time
#include <atomic>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "rt/latency_histogram.hpp"
#include "rt/spsc_ring.hpp"

namespace rtdyna::fw {

enum class EpisodeEnd : uint8_t { Timeout, Terminal, Limit, Fault, Stopped };
const char* to_string(EpisodeEnd e) noexcept;

// Bits of CycleRecord::flags.
enum CycleFlag : uint8_t {
    kCycleFresh = 1,      // a fresh state arrived
    kCycleZeroed = 2,     // a zero command was sent (safety, fault, reset, stop)
    kCycleFault = 4,      // the watchdog is not Running
    kCycleReset = 8,      // between episodes (reset in progress)
    kCycleOverrun = 16,   // the previous cycle overran its deadline
};

enum class EventKind : uint8_t { Fault, Recovered, Limit, ResetDone, ResetTimeout, Stop, GaveUp, Info };
const char* to_string(EventKind k) noexcept;

struct CycleRecord {
    uint64_t cycle = 0;
    int64_t t_ns = 0;          // since the run started
    uint32_t episode = 0;
    uint8_t test = 0;
    uint8_t dim = 0;
    int8_t action = -1;        // -1: none (zero command)
    uint8_t flags = 0;
    float x[6] = {};
    float u[2] = {};
    float reward = 0.0f;
    uint32_t wake_latency_ns = 0;
    uint32_t cycle_time_ns = 0;    // wake to the end of the cycle's work
    uint32_t wake_to_cmd_ns = 0;   // wake to the command having been sent
};

struct EpisodeRecord {
    uint32_t episode = 0;
    uint8_t test = 0;
    EpisodeEnd end = EpisodeEnd::Timeout;
    uint32_t steps = 0;
    double ret = 0.0;
    double t_start_s = 0.0;
    double t_end_s = 0.0;
    uint64_t planning_updates = 0;  // during this episode
};

// A test trial cut by a fault or by the stop has no comparable return: the summary's figures, the
// progress line's "last test" and the control cycle's last test return count the complete ones
// only. Any thread, the control thread included.
inline bool complete_test(const EpisodeRecord& e) noexcept {
    return e.test && e.end != EpisodeEnd::Fault && e.end != EpisodeEnd::Stopped;
}

struct EventRecord {
    EventKind kind = EventKind::Info;
    int64_t t_ns = 0;
    int32_t code = 0;     // a WatchdogFault or LimitHit value
    int32_t index = -1;   // state/actuator index (limits)
    double value = 0.0;
    char text[48] = {};   // the code's name (written by the control thread from a literal)
};

struct LogRecord {
    enum class Kind : uint8_t { Cycle, Episode, Event } kind = Kind::Cycle;
    CycleRecord cycle;
    EpisodeRecord episode;
    EventRecord event;
};

using LogRing = rt::SpscRing<LogRecord, 4096>;

// What the progress line reads from other threads (each callable must be thread-safe, e.g. a
// relaxed atomic load); any may be empty.
struct ProgressSources {
    std::function<uint64_t()> planning_updates;  // total so far
    std::function<uint64_t()> overruns;          // control loop overruns so far
};

struct LoggerConfig {
    std::string dir;
    std::FILE* progress = stdout;  // null: no progress line
    double progress_every_s = 1.0;
    bool best_effort = false;      // marks the latency figures of the progress line
    bool write_cycles = true;
};

class Logger {
public:
    // Setup: opens the files (creating dir). error() says why when it could not.
    Logger(const LoggerConfig& cfg, ProgressSources sources);
    ~Logger();  // stop()
    Logger(const Logger&) = delete;
    Logger& operator=(const Logger&) = delete;

    const std::string& error() const noexcept { return error_; }

    // Control thread: one try_push; false (counted in dropped()) when the ring is full.
    bool push(const LogRecord& r) noexcept {
        if (ring_->try_push(r)) return true;
        dropped_.fetch_add(1, std::memory_order_relaxed);
        return false;
    }

    void start();
    // Drains what is left, flushes and closes the files, joins. Idempotent.
    void stop();
    // Logger thread's work, also callable directly in tests (no thread): drain + progress.
    void poll(int64_t now_ns);

    // After stop() (or from the thread that calls poll()).
    const std::vector<EpisodeRecord>& episodes() const noexcept { return episodes_; }
    const std::vector<EventRecord>& events() const noexcept { return events_; }
    uint64_t cycles_logged() const noexcept { return cycles_; }
    uint64_t dropped() const noexcept { return dropped_.load(std::memory_order_relaxed); }
    const rt::LatencyHistogram& latency() const noexcept { return latency_; }
    int progress_lines() const noexcept { return progress_lines_; }

private:
    void write(const LogRecord& r);
    void progress(int64_t now_ns);

    LoggerConfig cfg_;
    ProgressSources src_;
    std::string error_;
    std::unique_ptr<LogRing> ring_;
    std::FILE* cycles_f_ = nullptr;
    std::FILE* episodes_f_ = nullptr;
    std::FILE* events_f_ = nullptr;
    std::thread thread_;
    std::atomic<bool> stop_{false};
    std::atomic<uint64_t> dropped_{0};
    std::vector<EpisodeRecord> episodes_;
    std::vector<EventRecord> events_;
    rt::LatencyHistogram latency_{100000};
    uint64_t cycles_ = 0;
    int64_t last_t_ns_ = 0;          // newest cycle time seen
    int64_t next_progress_ns_ = -1;  // wall clock
    int64_t start_ns_ = -1;
    uint64_t last_updates_ = 0;
    int64_t last_updates_ns_ = 0;
    uint64_t cycles_at_last_progress_ = 0;
    double last_test_return_ = 0.0;
    bool have_test_ = false;
    bool stopped_ = false;  // the Stop event is written: the run is over, no progress line after it
    int progress_lines_ = 0;
    bool closed_ = false;
};

}  // namespace rtdyna::fw
