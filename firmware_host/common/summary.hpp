#pragma once
// The end-of-run summary of rtdyna: learning (rise time, final test return), planning throughput,
// control-loop latency and the real-time proof (allocations, minor faults on the control thread).
// Printed as text and, with --summary-json, written as JSON. Setup/shutdown code.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "firmware_host/common/logger.hpp"

namespace rtdyna::fw {

struct RunSummary {
    std::string board, task, algo, bus, log_dir, plots, exit_reason = "duration";
    int planners = 0;
    double duration_s = 0.0;         // real time the control loop ran
    double threshold = 0.0;          // rise threshold on the test return
    std::optional<double> rise_s;    // real time at the start of the first of 3 passing test trials
    std::optional<double> final_test_return;  // the last test trial's return
    std::optional<double> end_performance;    // mean of the last 10 test trials (Section VI)
    uint64_t episodes = 0, test_trials = 0, cycles = 0;
    double updates_per_s = 0.0, k_per_step = 0.0;
    double lat_min_us = 0, lat_p50_us = 0, lat_p99_us = 0, lat_p999_us = 0, lat_max_us = 0;
    double wake_to_cmd_p50_us = 0, wake_to_cmd_p99_us = 0, wake_to_cmd_max_us = 0;
    uint64_t overruns = 0;
    uint64_t missed_periods = 0;  // deadlines the loop skipped after overruns (a run ends on time)
    uint64_t rt_allocations = 0;
    long rt_minor_faults = 0;
    bool best_effort = false;
    uint64_t log_dropped = 0;
    uint64_t watchdog_trips = 0, limit_hits = 0;
    // What the board driver saw on the bus: frames for other nodes (ignored) and frames it
    // rejected (wrong length, bad checksum, unknown id of its own node...).
    uint64_t foreign_frames = 0, decode_errors = 0;
};

// Rise time over the test trials of a run (learner::rise_time on (t_start_s, return)).
std::optional<double> rise_from_episodes(const std::vector<EpisodeRecord>& eps, double threshold);
std::optional<double> final_test_return(const std::vector<EpisodeRecord>& eps);
std::optional<double> end_performance(const std::vector<EpisodeRecord>& eps, int last = 10);

// Multi-line text, every latency figure marked "(best-effort)" when s.best_effort.
std::string summary_text(const RunSummary& s);
// One JSON object with the keys of the issue (and a few more); null for absent values.
std::string summary_json(const RunSummary& s);
bool write_summary_json(const RunSummary& s, const std::string& path, std::string& err);
}  // namespace rtdyna::fw
