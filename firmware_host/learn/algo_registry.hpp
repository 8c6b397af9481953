#pragma once
// The learn program's algorithm registry. Adding an algorithm = adding one file in this folder
// (e.g. algo_dyna.cpp) that registers itself at static-initialisation time:
//
//   namespace { struct Opts { int threads = 1; } opts; }
//   static const bool registered = rtdyna::fw::learn::register_algo({
//       "dyna", "parallel DYNA (Algorithm 1)",
//       [](CLI::App& run) { run.add_option("--threads", opts.threads, "planning threads")
//                               ->group("dyna"); },
//       [] { return opts.threads < 1 ? std::string("--threads must be >= 1") : std::string(); },
//       [](const rtdyna::fw::learn::RunContext& ctx) { return std::make_unique<MyAgent>(...); },
//       /*deterministic=*/false});
//
// Program .cpp files are linked as objects (not from an archive), so the registration runs.
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "firmware_host/common/task_registry.hpp"
#include "learner/agent.hpp"
#include "learner/problem.hpp"

namespace CLI {
class App;
}

namespace rtdyna::fw::learn {

// What a factory gets for one run.
struct RunContext {
    const TaskEntry& task;
    const learner::Problem& problem;   // the task's Problem with any --alpha/--gamma/... overrides
    const learner::Environment& env;   // the true system (the experiment runs against it)
    std::size_t table_size;            // weight table size (--table-bits)
    int run_index;                     // 0-based
    uint64_t seed;                     // this run's seed (the experiment's generators use it too)
    double max_time_s;                 // this run's simulated-time budget
    uint64_t base_seed;                // --seed (every run's seed derives from it: run_seed())
};

struct AlgoInfo {
    std::string name;
    std::string summary;
    // Adds this algorithm's options to the `run` subcommand (put them in a group named after the
    // algorithm). May be empty.
    std::function<void(CLI::App& run)> add_options;
    // After parsing, when this algorithm was selected: "" if the options are fine, else a one-line
    // error naming the problem (the program exits with status 2). May be empty.
    std::function<std::string()> check;
    // One agent per run. Called on that run's worker thread; several runs may be created at once.
    // May throw std::exception (reported as that run's error).
    std::function<std::unique_ptr<learner::Agent>(const RunContext&)> make;
    // True when results are identical for the same seeds whatever --jobs is (no free-running threads).
    bool deterministic = true;
    // After parsing, when selected: true when its runs measure a K (--realtime-equivalent), the
    // only case --calibration-file applies to. Empty: never.
    std::function<bool()> calibrates;
    // Options of another algorithm's group that this one reads too (llfqi: the timing options
    // dyna registers). Any other option of another algorithm is refused when this one is selected.
    std::vector<std::string> borrowed_options = {};
};

// "" or the error for an option given to `run` that belongs to another algorithm than `algo`
// (its group): `--algo sarsa --lockstep 10` would run SARSA as if it had not been given.
std::string foreign_option(const CLI::App& run, const std::string& algo);

// Returns true (for `static const bool registered = register_algo(...)`). A second registration
// under an existing name replaces the first.
bool register_algo(AlgoInfo info);
const AlgoInfo* find_algo(std::string_view name);
std::vector<const AlgoInfo*> all_algos();

}  // namespace rtdyna::fw::learn
