// Checks and messages the learn subcommands share (commands.hpp).
#include <limits>
#include <string>

#include "firmware_host/common/task_registry.hpp"
#include "firmware_host/learn/commands.hpp"

namespace rtdyna::fw::learn {

std::string known_task_names() {
    std::string known;
    for (const TaskEntry& e : all_tasks()) known += (known.empty() ? "" : ", ") + std::string(e.name);
    return known;
}

std::string check_run_range(int first_run, int runs) {
    if (runs < 1 || runs > kMaxRuns)
        return "--runs must be in [1, " + std::to_string(kMaxRuns) + "] (got " + std::to_string(runs) + ")";
    if (first_run >= 1 && first_run <= std::numeric_limits<int>::max() - runs) return "";
    return "--first-run must be >= 1 and leave room for --runs (got " + std::to_string(first_run) + ")";
}

}  // namespace rtdyna::fw::learn
