// The logger thread (a normal, non-real-time thread): all file I/O and formatting of the run
// happens here, never on the control thread.
#include "firmware_host/common/logger.hpp"

#include <cerrno>
#include <chrono>
#include <cstring>
#include <sys/stat.h>
#include <time.h>

namespace rtdyna::fw {

const char* to_string(EpisodeEnd e) noexcept {
    switch (e) {
        case EpisodeEnd::Timeout: return "timeout";
        case EpisodeEnd::Terminal: return "terminal";
        case EpisodeEnd::Limit: return "limit";
        case EpisodeEnd::Fault: return "fault";
        case EpisodeEnd::Stopped: return "stopped";
    }
    return "?";
}

const char* to_string(EventKind k) noexcept {
    switch (k) {
        case EventKind::Fault: return "fault";
        case EventKind::Recovered: return "recovered";
        case EventKind::Limit: return "limit";
        case EventKind::ResetDone: return "reset";
        case EventKind::ResetTimeout: return "reset-timeout";
        case EventKind::Stop: return "stop";
        case EventKind::GaveUp: return "gave-up";
        case EventKind::Info: return "info";
    }
    return "?";
}

namespace {

int64_t now_ns() {
    timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return static_cast<int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

// mkdir -p
bool make_dirs(const std::string& dir, std::string& err) {
    std::string part;
    for (std::size_t i = 0; i <= dir.size(); ++i) {
        if (i == dir.size() || dir[i] == '/') {
            if (!part.empty() && ::mkdir(part.c_str(), 0755) != 0 && errno != EEXIST) {
                err = "cannot create log folder " + part + ": " + std::strerror(errno);
                return false;
            }
        }
        if (i < dir.size()) part += dir[i];
    }
    return true;
}

std::FILE* open_csv(const std::string& path, const char* header, std::string& err) {
    std::FILE* f = std::fopen(path.c_str(), "w");
    if (!f) {
        err = "cannot write " + path + ": " + std::strerror(errno);
        return nullptr;
    }
    std::setvbuf(f, nullptr, _IOFBF, 1 << 16);
    std::fputs(header, f);
    return f;
}

}  // namespace

Logger::Logger(const LoggerConfig& cfg, ProgressSources sources)
    : cfg_(cfg), src_(std::move(sources)), ring_(std::make_unique<LogRing>()) {
    episodes_.reserve(4096);
    if (!make_dirs(cfg_.dir, error_)) return;
    if (cfg_.write_cycles) {
        cycles_f_ = open_csv(cfg_.dir + "/cycles.csv",
                             "t_s,cycle,episode,test,x0,x1,x2,x3,x4,x5,action,u0,u1,reward,wake_latency_us,"
                             "cycle_time_us,wake_to_cmd_us,flags\n",
                             error_);
        if (!cycles_f_) return;
    }
    episodes_f_ = open_csv(cfg_.dir + "/episodes.csv",
                           "episode,kind,t_start_s,t_end_s,return,steps,planning_updates,k_per_step,end\n", error_);
    if (!episodes_f_) return;
    events_f_ = open_csv(cfg_.dir + "/events.log", "", error_);
}

Logger::~Logger() { stop(); }

void Logger::start() {
    if (thread_.joinable()) return;
    stop_.store(false);
    thread_ = std::thread([this] {
        while (!stop_.load(std::memory_order_relaxed)) {
            poll(now_ns());
            const timespec ts{0, 10'000'000};
            nanosleep(&ts, nullptr);
        }
    });
}

void Logger::stop() {
    stop_.store(true);
    if (thread_.joinable()) thread_.join();
    if (closed_) return;
    closed_ = true;
    // Whatever the control thread pushed last; no progress line after the end.
    LogRecord r;
    while (ring_->try_pop(r)) write(r);
    for (std::FILE** f : {&cycles_f_, &episodes_f_, &events_f_}) {
        if (*f) {
            std::fflush(*f);
            std::fclose(*f);
            *f = nullptr;
        }
    }
}

void Logger::poll(int64_t now) {
    LogRecord r;
    while (ring_->try_pop(r)) write(r);
    if (start_ns_ < 0) {
        start_ns_ = now;
        next_progress_ns_ = now + static_cast<int64_t>(cfg_.progress_every_s * 1e9);
        last_updates_ns_ = now;
        last_updates_ = src_.planning_updates ? src_.planning_updates() : 0;
    }
    if (cfg_.progress && !stopped_ && now >= next_progress_ns_) {
        progress(now);
        next_progress_ns_ += static_cast<int64_t>(cfg_.progress_every_s * 1e9);
        if (next_progress_ns_ < now) next_progress_ns_ = now + static_cast<int64_t>(cfg_.progress_every_s * 1e9);
    }
}

void Logger::write(const LogRecord& r) {
    switch (r.kind) {
        case LogRecord::Kind::Cycle: {
            const CycleRecord& c = r.cycle;
            ++cycles_;
            last_t_ns_ = c.t_ns;
            latency_.record_ns(c.wake_latency_ns, c.cycle);
            if (cycles_f_) {
                std::fprintf(cycles_f_, "%.6f,%llu,%u,%u", static_cast<double>(c.t_ns) * 1e-9,
                             static_cast<unsigned long long>(c.cycle), c.episode, c.test);
                for (int i = 0; i < 6; ++i) {
                    if (i < c.dim) std::fprintf(cycles_f_, ",%.6g", static_cast<double>(c.x[i]));
                    else std::fputs(",", cycles_f_);
                }
                std::fprintf(cycles_f_, ",%d,%.6g,%.6g,%.6g,%.3f,%.3f,%.3f,%u\n", c.action, static_cast<double>(c.u[0]),
                             static_cast<double>(c.u[1]), static_cast<double>(c.reward), c.wake_latency_ns * 1e-3,
                             c.cycle_time_ns * 1e-3, c.wake_to_cmd_ns * 1e-3, c.flags);
            }
            break;
        }
        case LogRecord::Kind::Episode: {
            const EpisodeRecord& e = r.episode;
            episodes_.push_back(e);
            if (complete_test(e)) {
                last_test_return_ = e.ret;
                have_test_ = true;
            }
            if (episodes_f_) {
                const double k = e.steps ? static_cast<double>(e.planning_updates) / e.steps : 0.0;
                std::fprintf(episodes_f_, "%u,%s,%.6f,%.6f,%.6f,%u,%llu,%.3f,%s\n", e.episode, e.test ? "test" : "learn",
                             e.t_start_s, e.t_end_s, e.ret, e.steps, static_cast<unsigned long long>(e.planning_updates),
                             k, to_string(e.end));
            }
            break;
        }
        case LogRecord::Kind::Event: {
            EventRecord e = r.event;
            e.text[sizeof e.text - 1] = '\0';
            events_.push_back(e);
            stopped_ = stopped_ || e.kind == EventKind::Stop;
            if (events_f_) {
                std::fprintf(events_f_, "%.6f %s %s", static_cast<double>(e.t_ns) * 1e-9, to_string(e.kind), e.text);
                if (e.index >= 0) std::fprintf(events_f_, " index=%d value=%.6g", e.index, e.value);
                std::fputc('\n', events_f_);
                std::fflush(events_f_);
            }
            if (cfg_.progress && e.kind != EventKind::ResetDone)
                std::fprintf(cfg_.progress, "[%7.2f s] %s: %s\n", static_cast<double>(e.t_ns) * 1e-9, to_string(e.kind),
                             e.text);
            break;
        }
    }
}

void Logger::progress(int64_t now) {
    const uint64_t updates = src_.planning_updates ? src_.planning_updates() : 0;
    const double dt = static_cast<double>(now - last_updates_ns_) * 1e-9;
    const double ups = dt > 0 ? static_cast<double>(updates - last_updates_) / dt : 0.0;
    const uint64_t dc = cycles_ - cycles_at_last_progress_;
    const double k = dc ? static_cast<double>(updates - last_updates_) / static_cast<double>(dc) : 0.0;
    last_updates_ = updates;
    last_updates_ns_ = now;
    cycles_at_last_progress_ = cycles_;
    const uint32_t episode = episodes_.empty() ? 0 : episodes_.back().episode + 1;
    char test[32];
    if (have_test_) std::snprintf(test, sizeof test, "%.1f", last_test_return_);
    else std::snprintf(test, sizeof test, "-");
    std::fprintf(cfg_.progress,
                 "[%7.2f s] episode %u | last test %s | %.3g updates/s | K %.0f/step | latency p99 %.0f us max %.0f us%s | "
                 "overruns %llu\n",
                 static_cast<double>(last_t_ns_) * 1e-9, episode, test, ups, k,
                 static_cast<double>(latency_.percentile_ns(99.0)) * 1e-3, static_cast<double>(latency_.max_ns()) * 1e-3,
                 cfg_.best_effort ? " (best-effort)" : "",
                 static_cast<unsigned long long>(src_.overruns ? src_.overruns() : 0));
    std::fflush(cfg_.progress);
    ++progress_lines_;
}

}  // namespace rtdyna::fw
