#pragma once
// The reproduction of Table II, Figure 6 and Figure 7 (Section VI) as a sweep of independent
// runs: the plan (one shell command per (row, task, seed), each writing its own small result
// files), and the report that merges whatever result files exist into the table and figures.
//
// Result layout (one folder, any number of hosts may fill it):
//   DIR/<row>/<task>/seed-<S>.json   `learn run --runs 1 --json` (the completion marker: written
//                                    last, by rename, so a killed run leaves none)
//   DIR/<row>/<task>/seed-<S>.csv    its learning curve (task,algo,run,sim_time_s,test_return)
//   DIR/<row>/<task>/seed-<S>.log    its output
// The statistics are learner/statistics.hpp's and the thresholds task_settings.hpp's: the report
// recomputes rise time and end performance from each curve with exactly the code `learn run` uses.
// Pure logic (no CLI): plan_command.cpp holds both subcommands.
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "learner/experiment.hpp"
#include "learner/statistics.hpp"

namespace rtdyna::fw::learn {

// Table II's four columns, by the task that fills them. The two-link column can be filled by
// `twolink` (Section V-A2's printed angle weight 5) or `twolink-grl` (weight 1, as the authors' code
// computes it, which reproduces Table II's SARSA(λ) end performance: docs/RESULTS.md).
inline const std::vector<std::string> kTable2Tasks = {"pendulum", "twolink", "cartdoublepole", "cartpole"};
inline constexpr const char* kTwolinkGrl = "twolink-grl";  // the other task of the two-link column
// The column a task fills (-1: none).
int task_index(const std::string& task);

// A published Table II cell (mean, 95 % CI half-width); absent where the paper has a blank.
struct PaperCell {
    double mean = 0, ci = 0;
};
struct PaperEntry {
    std::optional<PaperCell> rise, end;
};

// One row of the sweep: a Table II row, or a Figure 6 point (rise time at a fixed K).
struct SweepRow {
    std::string id;       // folder name, e.g. "dyna", "fig6-lwr-K1000"
    std::string label;    // Table II's name, e.g. "Parallel DYNA (1 thread)"
    std::string algo;     // --algo
    std::string flags;    // extra flags, e.g. "--threads 1 --realtime-equivalent"
    std::vector<std::string> tasks;  // tasks this row runs on (the paper's non-blank cells)
    bool table2 = true;   // false: a Figure 6 row
    // Figure 6 rows: K and whether the model is the true plant.
    long fig6_k = -1;
    bool fig6_perfect = false;
};

struct PlanConfig {
    std::string dir = "results/table2";
    std::string bin = "learn";  // the learn binary the lines call
    int runs = 25;              // the paper's run count
    std::optional<int> fig6_runs;  // default: runs
    uint64_t seed = 1;          // run i of every row uses seed + i
    std::optional<double> max_time_s;  // cap on every run's simulated time (default: per task)
    std::map<std::string, double> max_time_by_row;  // per-row caps (win over max_time_s)
    int threads = 1;            // P for the parallel rows (our core count for planning)
    std::vector<std::string> rows;   // row ids to include (empty: all)
    std::vector<std::string> tasks;  // columns to include (kTable2Tasks names; empty: all four)
    std::string twolink_task = kTwolinkGrl;  // the task that fills the two-link column
    std::vector<long> fig6_k = {100, 300, 1000, 3000, 10000};
    bool sogp_available = false;     // `--model sogp` exists in this build
    // How the DYNA rows' --realtime-equivalent runs measure K: lockstep_run (one lockstep
    // learning run per cell, its K kept in the cell's calibration.txt for the cell's other runs) or
    // random_model (each run its own few seconds on a random-action model; learn run's default).
    enum class Calibration { lockstep_run, random_model } calibrate = Calibration::lockstep_run;
};

// Every row the plan knows (Table II rows we implement, then Figure 6's), filtered by cfg.
std::vector<SweepRow> sweep_rows(const PlanConfig& cfg);
// The paper's Table II (rows by id; PILCO under "pilco").
std::optional<PaperEntry> paper_value(const std::string& row_id, const std::string& task);
// Table II's row labels (for PILCO too).
std::string paper_label(const std::string& row_id);

struct PlannedRun {
    std::string row, task;
    uint64_t seed = 0;
    std::string stem;     // DIR/<row>/<task>/seed-<S> (no extension)
    // A prior guess of its wall time before any run of its row finished: real-time-equivalent
    // runs take about their simulated budget (0: no guess).
    double wall_guess_s = 0;
    std::string command;  // one shell line; does nothing when the run's result already exists
};
// In seed order: every cell's first run comes before any cell's second, so that under GNU parallel
// the cells' lockstep-run calibrations run side by side in the first runs, and the later runs find
// their K in the cell's file instead of waiting for it.
std::vector<PlannedRun> plan_runs(const PlanConfig& cfg);

// ---- Results ----
// Writes `text` as the whole of `path`; false on any error.
bool write_whole_file(const std::string& path, const std::string& text);

struct RunFile {
    std::string row, task;
    uint64_t seed = 0;
    std::vector<learner::CurvePoint> curve;
    double wall_s = 0, max_time_s = 0;
    std::optional<double> k;  // k_chosen (DYNA, LLFQI)
};
// A seed-<S>.json that is not a finished run's result: garbage, empty, truncated, a folder, or its
// curve (.csv) missing or damaged. `learn run` writes both by rename, so this is damage from
// outside a run (a copy between hosts cut short, a full disk, an edit).
struct UnreadableResult {
    std::string file;  // the file at fault (the .json or the .csv)
    std::string why;
};
// Reads DIR/<row>/<task>/seed-<S>.json (+ .csv); a result that does not read is not a run: it is
// skipped and named in `unreadable`.
std::vector<RunFile> load_results(const std::string& dir, std::vector<UnreadableResult>* unreadable = nullptr);
// A planned run's result: none yet, a finished run's (its .json and .csv read as `load_results`
// reads them), or damaged (why names the file at fault). A damaged result is not done, and the
// run's line does nothing while its .json is there.
enum class RunState { Absent, Finished, Damaged };
RunState run_state(const PlannedRun& r, UnreadableResult* why = nullptr);
// Parses one run's CSV text into its curve (false on a malformed line or a time going back).
bool parse_curve_csv(const std::string& text, std::vector<learner::CurvePoint>& out);
// The value of a numeric field in a flat JSON object written by `learn run` (nullopt: absent, null
// or not finite).
std::optional<double> json_number(const std::string& text, const std::string& key);

struct CellStats {
    int runs = 0, reached = 0;
    learner::MeanCI rise, end;  // rise over the runs that reached the threshold
    double wall_s = 0;          // summed over runs
    double max_time_s = 0;      // largest budget among the runs
    std::optional<double> k_mean;
};
// Statistics of the runs of one (row, task), with the task's rise threshold (task_settings).
CellStats cell_stats(const std::vector<RunFile>& runs, const std::string& row, const std::string& task);

// The task whose runs fill `column` (a kTable2Tasks entry) in the report: `twolink-grl` when any
// run of it exists, else the column's own name.
std::string column_task(const std::vector<RunFile>& runs, const std::string& column);

// True when [a.mean ± a.ci] and [b.mean ± b.ci] overlap (a CI of 0 is a point).
bool ci_overlap(double m1, double c1, double m2, double c2) noexcept;

struct ReportMeta {
    std::string title_note;  // e.g. "reduced: 2 runs per cell, --max-time 120 s, 2 cores"
    std::string command;     // how it was produced
    std::optional<double> elapsed_wall_s;
    int cores = 0;
    std::string figures_rel = "figures";  // figure paths relative to the markdown file
    std::vector<std::string> figures;     // PNG file names to show (write_figures' made)
    std::vector<std::string> not_merged;  // result files skipped as unreadable (named in the section)
};
// Table II in Markdown, ours beside the paper's, non-overlapping CIs marked.
std::string table2_markdown(const std::vector<RunFile>& runs, const ReportMeta& meta);

// Replaces the text between the markers in `doc` (appending the markers at the end if absent);
// text outside the markers is left byte for byte.
inline constexpr const char* kBeginMarker = "<!-- table2:begin -->";
inline constexpr const char* kEndMarker = "<!-- table2:end -->";
std::string replace_marked(const std::string& doc, const std::string& section);
// Why replace_marked would lose text of `doc` ("" if it would not): a begin marker without its end
// (or the other way round, or either twice) would have the next report replace everything from
// the first begin to the section appended after it.
std::string marker_problem(const std::string& doc);

// Figure 7: mean and 95 % band over runs of the test return at log-spaced times (each run's curve
// held piecewise constant between test trials); only times every run has reached.
struct BandPoint {
    double t = 0, mean = 0, lo = 0, hi = 0;
};
std::vector<BandPoint> curve_band(const std::vector<const RunFile*>& runs, int points = 60);

// Writes the gnuplot data and scripts into data_dir and runs gnuplot to make the PNGs in fig_dir:
// table2-fig6.png and table2-fig7-<task>.png (prefixed: other sections have their own figures).
// Both folders must exist. A PNG is replaced only when gnuplot made it whole. `failed` names the
// figures that should have been made and were not (a write error, gnuplot's failure); `notes` the
// ones there is no data for.
struct Figures {
    std::vector<std::string> made;    // PNG file names
    std::vector<std::string> failed;  // one message per figure
    std::vector<std::string> notes;
};
Figures write_figures(const std::vector<RunFile>& runs, const std::string& data_dir, const std::string& fig_dir);

}  // namespace rtdyna::fw::learn
