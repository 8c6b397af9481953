#pragma once
// `rtdyna report DIR`: turns a log folder into PNG plots with gnuplot (gnuplot-nox):
//   DIR/learning_curve.png  return of every episode over time (tests highlighted, rise threshold)
//   DIR/latency_hist.png    the control loop's wake-up latency histogram (log scale)
// Reads DIR/episodes.csv, DIR/latency.hist (cyclictest --histfile format) and, when present,
// DIR/summary.json (threshold). Writes DIR/plots.gp (the script, kept for editing). Setup code.
#include <string>

namespace rtdyna::fw {

struct ReportResult {
    bool ok = false;
    std::string message;  // the PNGs written, or what went wrong (one line)
    std::string plots;    // comma-separated paths of the PNGs written
    bool not_a_log_folder = false;  // dir has no rtdyna log: a bad argument, not a failure
};

// gnuplot: the program to run ("gnuplot" from PATH by default).
ReportResult make_report(const std::string& dir, const std::string& gnuplot = "gnuplot");

}  // namespace rtdyna::fw
