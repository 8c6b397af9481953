#include "rt/realtime_setup.hpp"

#include <fcntl.h>
#include <sched.h>
#include <signal.h>
#include <sys/mman.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>

namespace rtdyna::rt {

const char* rt_error_name(RtError e) noexcept {
    switch (e) {
        case RtError::ok: return "ok";
        case RtError::sched_fifo_denied: return "sched_fifo_denied";
        case RtError::memory_lock_denied: return "memory_lock_denied";
        case RtError::invalid_cpu: return "invalid_cpu";
        case RtError::invalid_priority: return "invalid_priority";
        case RtError::invalid_period: return "invalid_period";
        case RtError::stack_unavailable: return "stack_unavailable";
        case RtError::thread_create_failed: return "thread_create_failed";
        case RtError::already_running: return "already_running";
    }
    return "unknown";
}

const char* rt_error_message(RtError e) noexcept {
    switch (e) {
        case RtError::ok: return "ok";
        case RtError::sched_fifo_denied:
            return "SCHED_FIFO denied (EPERM): missing CAP_SYS_NICE, or an rtprio limit below the priority "
                   "(ulimit -r; 'rtprio' in /etc/security/limits.conf); run as root or pass --best-effort";
        case RtError::memory_lock_denied:
            return "mlockall denied: missing CAP_IPC_LOCK, or a memlock limit too small "
                   "(ulimit -l unlimited; 'memlock' in /etc/security/limits.conf); run as root or pass --best-effort";
        case RtError::invalid_cpu: return "the requested CPU does not exist or is not in this process's affinity mask";
        case RtError::invalid_priority: return "priority outside the SCHED_FIFO range 1..99";
        case RtError::invalid_period: return "period must be positive";
        case RtError::stack_unavailable: return "could not map the loop thread's stack";
        case RtError::thread_create_failed: return "pthread_create failed for the loop thread";
        case RtError::already_running: return "the loop is already running";
    }
    return "unknown real-time error";
}

bool rt_error_is_privilege(RtError e) noexcept {
    return e == RtError::sched_fifo_denied || e == RtError::memory_lock_denied;
}

int rt_exit_status(RtError e, bool best_effort) noexcept {
    if (e == RtError::ok) return 0;
    if (rt_error_is_privilege(e) && best_effort) return 0;
    return 2;
}

bool cpu_allowed(int cpu) noexcept {
    cpu_set_t allowed;
    CPU_ZERO(&allowed);
    return cpu >= 0 && cpu < CPU_SETSIZE && sched_getaffinity(0, sizeof allowed, &allowed) == 0 &&
           CPU_ISSET(cpu, &allowed);
}

namespace {
int real_mlockall(int flags) { return ::mlockall(flags); }
int real_open_dma(const char* path) { return ::open(path, O_WRONLY | O_CLOEXEC); }
RtSyscalls g_calls = real_rt_syscalls();
}  // namespace

RtSyscalls real_rt_syscalls() noexcept {
    RtSyscalls s;
    s.mlockall = real_mlockall;
    s.pthread_create = ::pthread_create;
    s.open_dma_latency = real_open_dma;
    return s;
}

const RtSyscalls& rt_syscalls() noexcept { return g_calls; }

ScopedRtSyscalls::ScopedRtSyscalls(const RtSyscalls& fake) noexcept : saved_(g_calls) {
    if (fake.mlockall) g_calls.mlockall = fake.mlockall;
    if (fake.pthread_create) g_calls.pthread_create = fake.pthread_create;
    if (fake.open_dma_latency) g_calls.open_dma_latency = fake.open_dma_latency;
}
ScopedRtSyscalls::~ScopedRtSyscalls() { g_calls = saved_; }

RealtimeSetup::~RealtimeSetup() { release(); }

void RealtimeSetup::release() noexcept {
    if (dma_fd_ >= 0) ::close(dma_fd_);
    dma_fd_ = -1;
}

RtError RealtimeSetup::apply(const RealtimeOptions& opt) noexcept {
    RtError result = RtError::ok;
    if (opt.lock_memory && !locked_) {
        if (g_calls.mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
            locked_ = true;
        } else {
            // EPERM: no CAP_IPC_LOCK and a zero limit; ENOMEM: the limit is too small.
            result = RtError::memory_lock_denied;
            if (opt.best_effort) degraded_ = true;
            else return result;
        }
    }
    if (opt.hold_dma_latency && dma_fd_ < 0 && opt.dma_latency_path) {
        // The kernel keeps the PM QoS request (no deep C-states) while the file stays open.
        const int fd = g_calls.open_dma_latency(opt.dma_latency_path);
        if (fd >= 0) {
            const int32_t zero = 0;
            if (::write(fd, &zero, sizeof zero) == static_cast<ssize_t>(sizeof zero)) dma_fd_ = fd;
            else ::close(fd);
        }
    }
    return result;
}

namespace {
std::atomic<bool> g_stop{false};
static_assert(std::atomic<bool>::is_always_lock_free, "the stop flag must be lock-free to be signal-safe");
extern "C" void on_stop_signal(int) { g_stop.store(true, std::memory_order_relaxed); }
}  // namespace

const std::atomic<bool>& install_stop_signals() noexcept {
    struct sigaction sa {};
    sa.sa_handler = on_stop_signal;
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = 0;  // no SA_RESTART: let blocking calls in the main thread return EINTR
    ::sigaction(SIGINT, &sa, nullptr);
    ::sigaction(SIGTERM, &sa, nullptr);
    return g_stop;
}

void clear_stop_signal() noexcept { g_stop.store(false, std::memory_order_relaxed); }

}  // namespace rtdyna::rt
