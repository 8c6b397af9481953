#pragma once
// The [virtual] section of a board TOML file (docs/protocols.md): realism of a virtual board, and
// the limits its timing has wherever it comes from (the file or vplant's flags). Setup only.
#include <cstdint>
#include <string>

#include "boards/virtual/virtual_board.hpp"

namespace rtdyna::boards {

// The internal plant step, in us. Below 50 us the board thread's own work no longer fits a tick;
// above 100 ms a step is longer than every task's control step (30-50 ms): commands would wait
// ticks to reach the plant.
inline constexpr double kMinTickUs = 50;
inline constexpr double kMaxTickUs = 100'000;
// The longest delay at any tick (kMaxDelayTicks of kMaxTickUs): a bound that keeps the
// conversion to nanoseconds defined before delay_problem() counts the ticks.
inline constexpr double kMaxDelayMs = kMaxDelayTicks * kMaxTickUs / 1000;

// "" when the board can play a transport delay of delay_ns back at a tick of tick_ns (the delay
// counts in whole ticks, rounded down, and the board holds kMaxDelayTicks of them), else why not,
// with both values.
std::string delay_problem(int64_t delay_ns, int64_t tick_ns);

// "" on success (also when the file has no [virtual] section), else one line naming the problem.
// parse_virtual_config: the same on the file's text, `path` naming it in errors. state_dim > 0:
// `initial` must have exactly that many numbers (the board's state). initial_given, when not
// null: whether the file set `initial` (else the caller chooses the start state).
std::string load_virtual_config(const std::string& path, VirtualConfig& vc, int state_dim = 0,
                                bool* initial_given = nullptr);
std::string parse_virtual_config(const std::string& text, const std::string& path, VirtualConfig& vc,
                                 int state_dim = 0, bool* initial_given = nullptr);

}  // namespace rtdyna::boards
