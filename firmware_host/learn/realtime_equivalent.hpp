#pragma once
// Real-time-equivalent K (issue 4), measured once per (algorithm, task) and reused by every run:
// an algorithm's sustained update rate on a model of a given size, as K = rate × control step,
// or (dyna's --calibrate realtime-run) the K a real-time run made.
#include <cstdint>
#include <functional>
#include <string>

#include "firmware_host/learn/algo_registry.hpp"

namespace rtdyna::fw::learn {

// The bounds of K and of its measurement, for dyna's and llfqi's options alike:
// - --lockstep K in [1, 10^8]: K = 0 would be SARSA without saying so, and 10^8 is about 100 times
//   the Ks LLFQI calibrates to (dyna's are about 2·10^4): more is a typo that would take days of
//   wall time per simulated second;
// - a calibration model of 100 to 10^7 transitions (bench-planning's largest): on fewer the
//   predictions fail at once, and the rate measured is not planning's (a 0-transition model gave
//   K = 2.3·10^6);
// - a calibration of at most 10 minutes.
inline constexpr long kMaxLockstepK = 100'000'000;
inline constexpr long kMinCalibrateSize = 100;
inline constexpr long kMaxCalibrateSize = 10'000'000;
inline constexpr double kMaxCalibrateSeconds = 600;

// `learn run --calibration-file FILE`: the Ks calibrated_k measures are kept in FILE and read back
// by later runs of the same configuration, in this process or another (the runs of one cell of a
// `learn plan` sweep then share one measurement: the first to take FILE.lock measures, the others
// wait for it). `identity` names the configuration (the run's options but for those that differ
// between runs of one cell); a FILE made by another is refused, so a K is never reused for a
// configuration it was not measured on. Call once, before any run starts. Returns "" or a one-line
// error: FILE unreadable, not a calibration file, or another configuration's.
std::string use_calibration_file(const std::string& path, const std::string& identity);

// K measured once per (key, task) by measure() and reused. Thread-safe (runs of --jobs share the
// cache); the first caller measures while the others wait, so a measurement runs alone. With a
// calibration file, a K found there is used as it is, and a K measured is added to it (by rename,
// so a killed run leaves the old file whole); a file that turned bad meanwhile throws.
uint64_t calibrated_k(const RunContext& ctx, const std::string& key, const std::function<uint64_t()>& measure);

// rate(size): updates per second on a model of `size` transitions. report(rate, size, k): one line
// saying what was measured. calibrate_size < 0: min(10000, budget / control step), at least 100.
uint64_t realtime_equivalent_k(const RunContext& ctx, const char* algo, long calibrate_size,
                               const std::function<double(long size)>& rate,
                               const std::function<void(double rate, long size, uint64_t k)>& report);

}  // namespace rtdyna::fw::learn
