#pragma once
// Process-wide real-time setup and the privilege errors it can meet.
//
//  * RtError: every way real-time setup can fail, each with a one-line message that names what is
//    missing (CAP_SYS_NICE or the rtprio limit for SCHED_FIFO; CAP_IPC_LOCK or the memlock limit
//    for mlockall), and the exit status to use (2, unless running best-effort).
//  * RealtimeSetup (RAII): mlockall(MCL_CURRENT|MCL_FUTURE) and /dev/cpu_dma_latency held at 0 for
//    as long as the object lives (closing the file restores the system's default).
//  * RtSyscalls: the seam through which rt/ makes its privileged calls, so a test can fake EPERM.
//  * install_stop_signals(): SIGINT/SIGTERM set one async-signal-safe flag that loops can watch.
//
// All of this is setup code, called from the main thread before the real-time threads start.
#include <pthread.h>

#include <atomic>

namespace rtdyna::rt {

enum class RtError {
    ok = 0,
    sched_fifo_denied,     // EPERM creating a SCHED_FIFO thread
    memory_lock_denied,    // mlockall refused (EPERM / ENOMEM against RLIMIT_MEMLOCK)
    invalid_cpu,           // the CPU does not exist or is not allowed to this process
    invalid_priority,      // outside sched_get_priority_min/max(SCHED_FIFO)
    invalid_period,        // period <= 0
    stack_unavailable,     // could not map or lock the loop's stack
    thread_create_failed,  // pthread_create failed for another reason
    already_running,
};

// Stable identifier ("sched_fifo_denied") and one-line human message.
const char* rt_error_name(RtError e) noexcept;
const char* rt_error_message(RtError e) noexcept;
// True for the errors --best-effort may override (missing privileges, not bad arguments).
bool rt_error_is_privilege(RtError e) noexcept;
// 0 for ok; for a privilege error 0 when best_effort (the caller degrades) else 2; 2 otherwise.
int rt_exit_status(RtError e, bool best_effort) noexcept;

// Whether `cpu` exists and this process may run on it (its affinity mask): the check behind
// RtError::invalid_cpu, for programs to refuse a bad CPU flag before anything starts.
bool cpu_allowed(int cpu) noexcept;

// The privileged calls rt/ makes. Tests replace members (e.g. with a function returning EPERM)
// through ScopedRtSyscalls; programs never touch this.
struct RtSyscalls {
    int (*mlockall)(int flags) = nullptr;  // returns 0 or -1 with errno set
    int (*pthread_create)(pthread_t*, const pthread_attr_t*, void* (*)(void*), void*) = nullptr;  // returns 0 or an errno
    int (*open_dma_latency)(const char* path) = nullptr;  // returns an fd or -1 with errno set
};
RtSyscalls real_rt_syscalls() noexcept;
const RtSyscalls& rt_syscalls() noexcept;

class ScopedRtSyscalls {
public:
    explicit ScopedRtSyscalls(const RtSyscalls& fake) noexcept;  // null members keep the real call
    ~ScopedRtSyscalls();
    ScopedRtSyscalls(const ScopedRtSyscalls&) = delete;
    ScopedRtSyscalls& operator=(const ScopedRtSyscalls&) = delete;

private:
    RtSyscalls saved_;
};

struct RealtimeOptions {
    bool lock_memory = true;
    bool hold_dma_latency = true;
    bool best_effort = false;  // go on without the locks when privileges are missing
    const char* dma_latency_path = "/dev/cpu_dma_latency";
};

class RealtimeSetup {
public:
    RealtimeSetup() = default;
    ~RealtimeSetup();
    RealtimeSetup(const RealtimeSetup&) = delete;
    RealtimeSetup& operator=(const RealtimeSetup&) = delete;

    // Locks memory and holds the DMA latency request. Returns ok, or the privilege error met; with
    // best_effort a privilege error is remembered (degraded()) and the result is still the error,
    // so the caller can print it as a warning. A missing /dev/cpu_dma_latency is never an error
    // (dma_latency_held() says whether it is held).
    RtError apply(const RealtimeOptions& opt) noexcept;

    bool memory_locked() const noexcept { return locked_; }
    bool dma_latency_held() const noexcept { return dma_fd_ >= 0; }
    bool degraded() const noexcept { return degraded_; }
    void release() noexcept;  // closes the DMA latency request (memory stays locked)

private:
    int dma_fd_ = -1;
    bool locked_ = false;
    bool degraded_ = false;
};

// Installs SIGINT and SIGTERM handlers that set the returned flag (a lock-free atomic: storing to
// it is async-signal-safe). Pass its address as PeriodicConfig::stop_flag.
const std::atomic<bool>& install_stop_signals() noexcept;
// For tests and restarts.
void clear_stop_signal() noexcept;

}  // namespace rtdyna::rt
