#pragma once
// The subcommands of `learn`: options filled by CLI11 in main.cpp, executed here.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "learner/weight_table.hpp"

namespace rtdyna::fw::learn {

struct RunOptions {
    std::string tasks = "pendulum";  // comma-separated, or "all" (the four simulated tasks)
    std::string algo = "sarsa";
    int runs = 10;
    int first_run = 1;  // runs first_run .. first_run + runs - 1, seeded as in one longer batch
    uint64_t seed = 1;
    std::optional<double> max_time_s;   // default: per task (task_settings)
    std::optional<double> threshold;    // default: per task (task_settings)
    std::string csv, json;
    int jobs = 1;
    int table_bits = learner::kDefaultTableBits;
    std::optional<double> alpha, gamma, lambda, epsilon;  // Table I overrides
    std::optional<double> q_init;                          // initial Q override (spread 0)
    bool quiet = false;
    double progress_every_s = 60;  // a progress line within a run at most this often (0: every test trial)
    std::string calibration_file;  // --calibration-file (realtime_equivalent.hpp)
    std::string identity;          // the options but the per-run ones: whose Ks the calibration file holds
};

struct RolloutOptions {
    std::string task;
    std::string state;    // "v1,v2,..."
    std::string actions;  // "i1,i2,..."
};

struct HashStatsOptions {
    std::string task = "pendulum";
    double max_time_s = 1000;
    int table_bits = learner::kDefaultTableBits;
    uint64_t seed = 1;
};

struct ModelErrorOptions {
    std::string task;
    std::string data = "sarsa";  // random | sarsa
    long model_size = 4000;      // transitions
    int horizon = 20;            // open-loop steps
    int queries = 20000;         // one-step comparisons (a tenth as many open-loop rollouts)
    double eps = 0.5;            // approximate kNN search, as learn run's default
    std::string knn_distance = "periodic";  // periodic | plain (LwrConfig::periodic_distance)
    std::string reward_fit = "linear";      // linear | quadratic (LwrConfig::reward_fit)
    uint64_t seed = 1;
};

// The start states of a run's trials (learn starts): test trials with their distance to the
// nearest earlier learning start.
inline constexpr int kMaxStartsTrials = 20000;  // the distances cost trials^2 / 2
struct StartsOptions {
    std::string task;
    uint64_t seed = 1;
    int first_run = 1;
    int runs = 1;
    int trials = 100;  // learning trials (each followed by its test trial)
};

// The longest --max-time: 116 days of simulated learning, 500 times the longest default budget
// (task_settings.cpp). A run keeps one curve point per trial in memory, and a larger value is a
// typo that would run for ever.
inline constexpr double kMaxSimulatedSeconds = 1e7;

// Exit status: 0 ok, 2 bad arguments (one line on stderr), 1 a run failed.
int run_command(const RunOptions& o);
int rollout_command(const RolloutOptions& o);
int list_command();
int hashstats_command(const HashStatsOptions& o);
int model_error_command(const ModelErrorOptions& o);
int starts_command(const StartsOptions& o);

// "pendulum, twolink, ...": every task's name, for an unknown-task error.
std::string known_task_names();

// The --runs / --first-run rule of learn run, learn starts and learn plan: "" if the range is
// good, else the error message. At most kMaxRuns runs: a batch holds every run's outcome in memory
// (2·10^9 runs ended in std::bad_alloc), and 10^5 is 4 000 times the paper's 25.
inline constexpr int kMaxRuns = 100'000;
std::string check_run_range(int first_run, int runs);

// Parses "a,b,c" into numbers; false (and a message naming the bad item) on any error.
bool parse_doubles(const std::string& text, std::vector<double>& out, std::string& err);
bool parse_ints(const std::string& text, std::vector<long>& out, std::string& err);

}  // namespace rtdyna::fw::learn
