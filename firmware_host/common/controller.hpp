#pragma once
// rtdyna's controller: wires a Config into the threads of a run and runs it to the end.
//
//   control thread   rt::PeriodicLoop (SCHED_FIFO, pinned, default the last core) -> ControlCycle
//   planners x P     learner::Dyna, pinned to the other cores (never the control core)
//   model thread     learner::Dyna (transition store + kd-tree rebuilds)
//   logger thread    Logger (CSV, progress line)
//   virtual board    boards::VirtualBoard (--bus loopback only)
//   main thread      periodic checkpoints, then the summary
//
// Setup and shutdown code; the real-time part is ControlCycle.
#include <atomic>
#include <cstdio>
#include <functional>
#include <string>

#include "firmware_host/common/controller_rig.hpp"
#include "firmware_host/common/run_config.hpp"
#include "firmware_host/common/summary.hpp"

namespace rtdyna::fw {

struct ControllerHooks {
    std::FILE* out = stdout;                   // progress lines, events, the summary
    std::FILE* err = stderr;                   // one-line errors
    const std::atomic<bool>* stop = nullptr;   // stop request (StopSignals::stop_flag())
    std::atomic<bool>* zeroed = nullptr;       // set when the motors were zeroed at the stop
    bool lock_memory = true;                   // mlockall + /dev/cpu_dma_latency
    bool make_plots = true;                    // run gnuplot at the end
    bool write_cycles = true;                  // cycles.csv
    RigOptions rig;                            // board config file, virtual board timing
    // Called once the rig is open and before the loop starts (tests: fault injection).
    std::function<void(Rig&)> on_rig_ready;
    // Called from the main thread about every 20 ms while the loop runs (tests).
    std::function<void(Rig&, double elapsed_s)> while_running;
};

// Default rise thresholds (test return), as in docs/RESULTS.md for the accelerated runs.
double default_rise_threshold(const std::string& task) noexcept;

// Runs one controller session. Returns the exit status: 0 (duration reached or stopped by a
// signal, checkpoint written), 1 (watchdog gave up, reset timeout, the checkpoint or a
// summary not written), 2 (bad configuration, refused checkpoint, missing real-time privileges without --best-effort).
int run_controller(const Config& cfg, const ControllerHooks& hooks, RunSummary* summary = nullptr);

}  // namespace rtdyna::fw
