#include "firmware_host/learn/task_settings.hpp"

#include <array>

namespace rtdyna::fw::learn {

namespace {
// See docs/RESULTS.md ("Rise-time thresholds") for why each value.
constexpr std::array<TaskSettings, 7> kSettings{{
    {"pendulum", -1000.0, 3000.0},
    {"pendulum-real", -1000.0, 3000.0},
    {"twolink", -250.0, 10000.0},
    {"twolink-pickplace", -250.0, 10000.0},
    {"cartdoublepole", 90.0, 10000.0},
    {"cartpole", -1000.0, 20000.0},
    {"twolink-grl", -100.0, 20000.0},
}};
}  // namespace

const TaskSettings* find_task_settings(std::string_view task) noexcept {
    for (const auto& s : kSettings)
        if (task == s.task) return &s;
    return nullptr;
}

}  // namespace rtdyna::fw::learn
