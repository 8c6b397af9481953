#include "rt/periodic_loop.hpp"

#include <sched.h>
#include <sys/mman.h>
#include <time.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace rtdyna::rt {

int64_t monotonic_ns() noexcept {
    timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return static_cast<int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

int64_t thread_cpu_ns() noexcept {
    timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return static_cast<int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

namespace {
timespec to_timespec(int64_t ns) noexcept {
    timespec ts;
    ts.tv_sec = static_cast<time_t>(ns / 1'000'000'000);
    ts.tv_nsec = static_cast<long>(ns % 1'000'000'000);
    return ts;
}
// Sanitizer runtimes put large per-thread state on the thread's stack and refuse small ones.
#if defined(__SANITIZE_THREAD__) || defined(__SANITIZE_ADDRESS__)
constexpr std::size_t kMinStack = 4u << 20;
#else
constexpr std::size_t kMinStack = 0;
#endif
std::size_t page_size() noexcept {
    const long p = sysconf(_SC_PAGESIZE);
    return p > 0 ? static_cast<std::size_t>(p) : 4096;
}
}  // namespace

PeriodicLoop::PeriodicLoop(const PeriodicConfig& cfg)
    : cfg_(cfg), latency_(cfg.histogram_bound_us), body_(cfg.histogram_bound_us) {
    const std::size_t page = page_size();
    std::size_t bytes = cfg_.stack_bytes < static_cast<std::size_t>(PTHREAD_STACK_MIN) * 4
                            ? static_cast<std::size_t>(PTHREAD_STACK_MIN) * 4
                            : cfg_.stack_bytes;
    if (bytes < kMinStack) bytes = kMinStack;
    bytes = (bytes + page - 1) / page * page;
    cfg_.stack_bytes = bytes;
    stack_map_bytes_ = bytes + page;
    void* m = mmap(nullptr, stack_map_bytes_, PROT_READ | PROT_WRITE,
                   MAP_PRIVATE | MAP_ANONYMOUS | MAP_STACK | MAP_POPULATE, -1, 0);
    if (m == MAP_FAILED) return;  // launch() reports stack_unavailable
    stack_map_ = m;
    // Guard page at the low end (stacks grow down): an overflow faults instead of corrupting.
    mprotect(m, page, PROT_NONE);
    // Prefault: write every page so the loop never takes a first-touch fault on its stack
    // (mlockall(MCL_FUTURE), when active, also keeps them resident).
    auto* base = static_cast<unsigned char*>(m) + page;
    for (std::size_t off = 0; off < bytes; off += page) static_cast<volatile unsigned char*>(base)[off] = 0;
    stack_ok_ = true;
}

PeriodicLoop::~PeriodicLoop() {
    request_stop();
    join();
    destroy_body();
    if (stack_map_) munmap(stack_map_, stack_map_bytes_);
}

void PeriodicLoop::destroy_body() noexcept {
    if (destroy_) destroy_(body_storage_);
    destroy_ = nullptr;
    call_ = nullptr;
}

RtError PeriodicLoop::launch() {
    if (cfg_.period_ns <= 0) return RtError::invalid_period;
    const int pmin = sched_get_priority_min(SCHED_FIFO), pmax = sched_get_priority_max(SCHED_FIFO);
    if (cfg_.priority < pmin || cfg_.priority > pmax) return RtError::invalid_priority;
    cpu_set_t cpus;
    CPU_ZERO(&cpus);
    if (cfg_.cpu >= 0) {
        if (!cpu_allowed(cfg_.cpu)) return RtError::invalid_cpu;
        CPU_SET(cfg_.cpu, &cpus);
    }
    if (!stack_ok_) return RtError::stack_unavailable;

    stop_.store(false, std::memory_order_relaxed);
    best_effort_ = false;
    const auto make_attr = [&](pthread_attr_t& a, bool fifo) {
        pthread_attr_init(&a);
        pthread_attr_setstack(&a, static_cast<unsigned char*>(stack_map_) + page_size(), cfg_.stack_bytes);
        if (cfg_.cpu >= 0) pthread_attr_setaffinity_np(&a, sizeof cpus, &cpus);
        if (fifo) {
            // Explicit attributes: do not inherit the creating thread's policy.
            pthread_attr_setinheritsched(&a, PTHREAD_EXPLICIT_SCHED);
            pthread_attr_setschedpolicy(&a, SCHED_FIFO);
            sched_param sp{};
            sp.sched_priority = cfg_.priority;
            pthread_attr_setschedparam(&a, &sp);
        } else {
            pthread_attr_setinheritsched(&a, PTHREAD_EXPLICIT_SCHED);
            pthread_attr_setschedpolicy(&a, SCHED_OTHER);
            sched_param sp{};
            pthread_attr_setschedparam(&a, &sp);
        }
    };

    running_.store(true, std::memory_order_release);
    pthread_attr_t attr;
    make_attr(attr, true);
    int rc = rt_syscalls().pthread_create(&thread_, &attr, &PeriodicLoop::entry, this);
    pthread_attr_destroy(&attr);
    if (rc == EPERM && cfg_.best_effort) {
        best_effort_ = true;
        make_attr(attr, false);
        rc = rt_syscalls().pthread_create(&thread_, &attr, &PeriodicLoop::entry, this);
        pthread_attr_destroy(&attr);
    }
    if (rc != 0) {
        running_.store(false, std::memory_order_release);
        if (rc == EPERM) return RtError::sched_fifo_denied;
        if (rc == EINVAL && cfg_.cpu >= 0) return RtError::invalid_cpu;
        return RtError::thread_create_failed;
    }
    joinable_ = true;
    if (cfg_.thread_name) {
        char name[16] = {};
        std::strncpy(name, cfg_.thread_name, sizeof name - 1);
        pthread_setname_np(thread_, name);
    }
    return RtError::ok;
}

void* PeriodicLoop::entry(void* self) noexcept {
    static_cast<PeriodicLoop*>(self)->run();
    return nullptr;
}

// Loop thread only. Real-time path: no allocation, no lock; system calls are the sleep and the
// vDSO clock reads.
void PeriodicLoop::run() noexcept {
    const int64_t period = cfg_.period_ns;
    const std::atomic<bool>* ext = cfg_.stop_flag;
    const auto stopping = [&]() noexcept {
        return stop_.load(std::memory_order_relaxed) || (ext && ext->load(std::memory_order_relaxed));
    };
    int64_t next = monotonic_ns() + period;
    uint64_t cycle = 0;
    while (!stopping()) {
        const timespec ts = to_timespec(next);
        int rc;
        while ((rc = clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr)) == EINTR) {
            if (stopping()) break;
        }
        const int64_t wake = monotonic_ns();
        if (stopping()) break;
        const int64_t lat = wake - next;
        latency_.record_ns(lat, cycle);
        const CycleInfo info{cycle, next, wake, lat};
        const bool go_on = call_(body_storage_, info);
        const int64_t end = monotonic_ns();
        body_.record_ns(end - wake, cycle);
        ++cycle;
        cycles_.store(cycle, std::memory_order_relaxed);
        if (!go_on || (cfg_.max_cycles && cycle >= cfg_.max_cycles)) break;
        next += period;
        if (end >= next) {
            // Overrun: skip every deadline already passed; the next cycle waits for a future one.
            const int64_t missed = (end - next) / period + 1;
            next += missed * period;
            overruns_.store(overruns_.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
            missed_.store(missed_.load(std::memory_order_relaxed) + static_cast<uint64_t>(missed),
                          std::memory_order_relaxed);
        }
    }
    running_.store(false, std::memory_order_release);
}

void PeriodicLoop::join() noexcept {
    if (!joinable_) return;
    pthread_join(thread_, nullptr);
    joinable_ = false;
}

LoopStats PeriodicLoop::stats() const noexcept {
    LoopStats s;
    s.cycles = cycles_.load(std::memory_order_relaxed);
    s.overruns = overruns_.load(std::memory_order_relaxed);
    s.missed_periods = missed_.load(std::memory_order_relaxed);
    s.best_effort = best_effort_;
    s.running = running();
    return s;
}

void PeriodicLoop::reset_stats() noexcept {
    if (running()) return;
    latency_.reset();
    body_.reset();
    cycles_.store(0);
    overruns_.store(0);
    missed_.store(0);
}

}  // namespace rtdyna::rt
