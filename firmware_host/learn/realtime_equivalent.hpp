#pragma once
// Real-time-equivalent K (issue 4), measured once per (algorithm, task) and reused by every run:
// an algorithm's sustained update rate on a model of a given size, as K = rate × control step,
// or (dyna's --calibrate realtime-run) the K a real-time run made.
#include <cstdint>
#include <functional>
#include <string>

#include "firmware_host/learn/algo_registry.hpp"

namespace rtdyna::fw::learn {

// K measured once per (key, task) by measure() and reused. Thread-safe (runs of --jobs share the
// cache); the first caller measures while the others wait, so a measurement runs alone.
uint64_t calibrated_k(const RunContext& ctx, const std::string& key, const std::function<uint64_t()>& measure);

// rate(size): updates per second on a model of `size` transitions. report(rate, size, k): one line
// saying what was measured. calibrate_size < 0: min(10000, budget / control step), at least 100.
uint64_t realtime_equivalent_k(const RunContext& ctx, const char* algo, long calibrate_size,
                               const std::function<double(long size)>& rate,
                               const std::function<void(double rate, long size, uint64_t k)>& report);

}  // namespace rtdyna::fw::learn
