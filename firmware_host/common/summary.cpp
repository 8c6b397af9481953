#include "firmware_host/common/summary.hpp"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>

#include "learner/statistics.hpp"

namespace rtdyna::fw {

std::optional<double> rise_from_episodes(const std::vector<EpisodeRecord>& eps, double threshold) {
    std::vector<learner::CurvePoint> curve;
    for (const auto& e : eps)
        if (complete_test(e)) curve.push_back({e.t_start_s, e.ret});
    return learner::rise_time(curve, threshold);
}

std::optional<double> final_test_return(const std::vector<EpisodeRecord>& eps) {
    for (auto it = eps.rbegin(); it != eps.rend(); ++it)
        if (complete_test(*it)) return it->ret;
    return std::nullopt;
}

std::optional<double> end_performance(const std::vector<EpisodeRecord>& eps, int last) {
    std::vector<learner::CurvePoint> curve;
    for (const auto& e : eps)
        if (complete_test(e)) curve.push_back({e.t_start_s, e.ret});
    return learner::end_performance(curve, last);
}

namespace {

std::string num(double v, const char* fmt = "%.6g") {
    if (!std::isfinite(v)) return "null";
    char b[64];
    std::snprintf(b, sizeof b, fmt, v);
    return b;
}
std::string num(const std::optional<double>& v) { return v ? num(*v) : "null"; }

std::string quote(const std::string& s) {
    std::string o = "\"";
    for (char c : s) {
        if (c == '"' || c == '\\') o += '\\';
        if (static_cast<unsigned char>(c) < 0x20) continue;
        o += c;
    }
    return o + "\"";
}

}  // namespace

std::string summary_text(const RunSummary& s) {
    const char* be = s.best_effort ? " (best-effort: no SCHED_FIFO/mlockall, not real-time figures)" : "";
    char b[2048];
    std::string t;
    // LLFQI's threads are evaluators (Algorithm 3): its "updates" are target refreshes.
    const bool llfqi = s.algo == "llfqi";
    std::snprintf(b, sizeof b, "== rtdyna summary: %s on %s, %s with %d %s, %.1f s (%s)\n", s.board.c_str(),
                  s.bus.c_str(), s.algo.c_str(), s.planners, llfqi ? "evaluator(s)" : "planner(s)", s.duration_s,
                  s.exit_reason.c_str());
    t += b;
    std::snprintf(b, sizeof b, "  rise time        %s (test return > %g three times running)\n",
                  s.rise_s ? (num(*s.rise_s, "%.1f") + " s").c_str() : "not reached", s.threshold);
    t += b;
    std::snprintf(b, sizeof b, "  final test return %s   end performance (last 10 tests) %s   episodes %llu (%llu tests)\n",
                  num(s.final_test_return).c_str(), num(s.end_performance).c_str(),
                  static_cast<unsigned long long>(s.episodes), static_cast<unsigned long long>(s.test_trials));
    t += b;
    std::snprintf(b, sizeof b, "  %s %.4g updates/s, K = %.1f updates per control step\n",
                  llfqi ? "evaluation      " : "planning        ", s.updates_per_s, s.k_per_step);
    t += b;
    std::snprintf(b, sizeof b,
                  "  control loop     %llu cycles, wake-up latency min %.0f p50 %.0f p99 %.0f p99.9 %.0f max %.0f us%s\n",
                  static_cast<unsigned long long>(s.cycles), s.lat_min_us, s.lat_p50_us, s.lat_p99_us, s.lat_p999_us,
                  s.lat_max_us, be);
    t += b;
    std::snprintf(b, sizeof b,
                  "                   wake-to-command p50 %.1f p99 %.1f max %.1f us, overruns %llu (%llu periods skipped)\n",
                  s.wake_to_cmd_p50_us, s.wake_to_cmd_p99_us, s.wake_to_cmd_max_us,
                  static_cast<unsigned long long>(s.overruns), static_cast<unsigned long long>(s.missed_periods));
    t += b;
    std::snprintf(b, sizeof b,
                  "  real-time proof  %llu allocations, %ld minor faults on the control thread; %llu watchdog trips, "
                  "%llu limit hits, %llu log records dropped\n"
                  "  bus              %llu frames for other nodes ignored, %llu rejected by the decoder\n",
                  static_cast<unsigned long long>(s.rt_allocations), s.rt_minor_faults,
                  static_cast<unsigned long long>(s.watchdog_trips), static_cast<unsigned long long>(s.limit_hits),
                  static_cast<unsigned long long>(s.log_dropped), static_cast<unsigned long long>(s.foreign_frames),
                  static_cast<unsigned long long>(s.decode_errors));
    t += b;
    std::snprintf(b, sizeof b, "  logs             %s (cycles.csv, episodes.csv, events.log, latency.hist, checkpoint.bin)\n",
                  s.log_dir.c_str());
    t += b;
    std::snprintf(b, sizeof b, "  plots            %s\n", s.plots.empty() ? "(none: rtdyna report DIR)" : s.plots.c_str());
    t += b;
    return t;
}

std::string summary_json(const RunSummary& s) {
    std::string j = "{";
    const auto kv = [&](const char* k, const std::string& v) {
        if (j.size() > 1) j += ", ";
        j += quote(k) + ": " + v;
    };
    const auto u = [](uint64_t v) { return std::to_string(v); };
    kv("rise_s", num(s.rise_s));
    kv("final_test_return", num(s.final_test_return));
    kv("updates_per_s", num(s.updates_per_s));
    kv("k_per_step", num(s.k_per_step));
    kv("lat_p50_us", num(s.lat_p50_us));
    kv("lat_p99_us", num(s.lat_p99_us));
    kv("lat_max_us", num(s.lat_max_us));
    kv("wake_to_cmd_p99_us", num(s.wake_to_cmd_p99_us));
    kv("overruns", u(s.overruns));
    kv("missed_periods", u(s.missed_periods));
    kv("rt_allocations", u(s.rt_allocations));
    kv("rt_minor_faults", std::to_string(s.rt_minor_faults));
    kv("best_effort", s.best_effort ? "true" : "false");
    kv("board", quote(s.board));
    kv("task", quote(s.task));
    kv("algo", quote(s.algo));
    kv("bus", quote(s.bus));
    kv("planners", std::to_string(s.planners));
    kv("duration_s", num(s.duration_s));
    kv("threshold", num(s.threshold));
    kv("end_performance", num(s.end_performance));
    kv("episodes", u(s.episodes));
    kv("test_trials", u(s.test_trials));
    kv("cycles", u(s.cycles));
    kv("lat_min_us", num(s.lat_min_us));
    kv("lat_p999_us", num(s.lat_p999_us));
    kv("wake_to_cmd_p50_us", num(s.wake_to_cmd_p50_us));
    kv("wake_to_cmd_max_us", num(s.wake_to_cmd_max_us));
    kv("watchdog_trips", u(s.watchdog_trips));
    kv("limit_hits", u(s.limit_hits));
    kv("foreign_frames", u(s.foreign_frames));
    kv("decode_errors", u(s.decode_errors));
    kv("log_dropped", u(s.log_dropped));
    kv("exit_reason", quote(s.exit_reason));
    kv("log_dir", quote(s.log_dir));
    return j + "}\n";
}

bool write_summary_json(const RunSummary& s, const std::string& path, std::string& err) {
    std::FILE* f = std::fopen(path.c_str(), "w");
    if (!f) {
        err = "cannot write " + path + ": " + std::strerror(errno);
        return false;
    }
    const std::string j = summary_json(s);
    const bool ok = std::fwrite(j.data(), 1, j.size(), f) == j.size();
    if (std::fclose(f) != 0 || !ok) {
        err = "cannot write " + path;
        return false;
    }
    return true;
}

}  // namespace rtdyna::fw
