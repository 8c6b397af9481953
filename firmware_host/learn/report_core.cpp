#include "firmware_host/learn/report_core.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "boards/text_file.hpp"
#include "firmware_host/learn/task_settings.hpp"

namespace rtdyna::fw::learn {

namespace fs = std::filesystem;

namespace {

struct PaperRow {
    const char* id;
    const char* label;
    // pendulum, two-link, cart-double-pole, cart-pole: rise mean, ci, end mean, ci (NAN: blank)
    double v[4][4];
};

constexpr double X = NAN;
// Table II of the paper (means and 95 % CI over 25 runs; PILCO over 10 successful runs).
const PaperRow kPaper[] = {
    {"sarsa", "SARSA(λ)", {{1201, 106, -870, 20}, {4242, 439, -77.7, 4.6}, {2424, 227, 95.0, 1.5}, {11697, 765, -437, 92}}},
    {"dyna", "Parallel DYNA", {{14.9, 2.0, -832, 6.6}, {82.6, 8.3, -65.7, 5.6}, {25.8, 4.1, 100.6, 0.3}, {342, 25, -521, 143}}},
    {"llfqi", "Parallel locally linear FQI",
     {{156, 33, -926, 37}, {325, 79, -99.8, 12}, {1780, 177, 99.3, 1.1}, {1151, 216, -257, 26}}},
    {"dyna-single", "Single threaded DYNA",
     {{34.7, 2.5, -817, 10}, {429, 17, -70.2, 8.8}, {182, 35, 99.7, 0.6}, {837, 84, -635, 253}}},
    {"sogp", "SOGP model", {{70.7, 7.6, -818, 7.4}, {X, X, X, X}, {706, 137, 96.9, 1.4}, {X, X, X, X}}},
    {"dyna-mean", "Deterministic LWR model",
     {{14.7, 1.4, -830, 7.3}, {83.4, 6.7, -64.7, 5.3}, {19.6, 2.0, 100.7, 0.3}, {X, X, X, X}}},
    {"dyna-current", "Current start states",
     {{16.2, 5.9, -868, 21}, {77.8, 17, -72.4, 4.9}, {22.8, 2.1, 101, 0.04}, {X, X, X, X}}},
    {"dyna-random", "Random start states",
     {{14.3, 2.2, -831, 11}, {84.3, 9.7, -63.4, 6.0}, {27.1, 4.0, 100.5, 0.4}, {X, X, X, X}}},
    {"dyna-known", "Known reward function",
     {{17.4, 2.3, -805, 3.9}, {65.8, 8.8, -72.2, 6.9}, {24.9, 3.1, 101, 0.07}, {23.0, 2.1, -298, 4.8}}},
    {"pilco", "PILCO* (quoted from the paper)", {{9.9, 5.0, -832, 50}, {X, X, X, X}, {16.5, 1.5, 100.5, 0.7}, {37.0, 14, -418, 32}}},
};

const PaperRow* paper_row(const std::string& id) {
    for (const PaperRow& r : kPaper)
        if (id == r.id) return &r;
    return nullptr;
}

std::vector<std::string> paper_tasks(const std::string& id) {
    std::vector<std::string> out;
    const PaperRow* r = paper_row(id);
    for (std::size_t i = 0; i < kTable2Tasks.size(); ++i)
        if (r && !std::isnan(r->v[i][0])) out.push_back(kTable2Tasks[i]);
    return out;
}

std::string shq(const std::string& s) {
    std::string o = "'";
    for (char c : s) {
        if (c == '\'') o += "'\\''";
        else o += c;
    }
    return o + "'";
}

// About the paper's precision: 3-4 significant digits, integers from 10 000 up.
std::string fmt(double v) {
    char b[32];
    if (std::fabs(v) >= 10000) std::snprintf(b, sizeof b, "%.0f", v);
    else std::snprintf(b, sizeof b, "%.4g", v);
    return b;
}

// CI half-widths: 3 significant digits.
std::string fmt_ci(double v) {
    char b[32];
    if (std::fabs(v) >= 1000) std::snprintf(b, sizeof b, "%.0f", v);
    else std::snprintf(b, sizeof b, "%.3g", v);
    return b;
}

const char* kFig7Rows[] = {"sarsa", "dyna", "llfqi", "dyna-single"};

}  // namespace

int task_index(const std::string& task) {
    if (task == kTwolinkGrl) return 1;
    for (std::size_t i = 0; i < kTable2Tasks.size(); ++i)
        if (kTable2Tasks[i] == task) return static_cast<int>(i);
    return -1;
}

std::string column_task(const std::vector<RunFile>& runs, const std::string& column) {
    if (column == "twolink")
        for (const RunFile& r : runs)
            if (r.task == kTwolinkGrl) return r.task;
    return column;
}

std::optional<PaperEntry> paper_value(const std::string& row_id, const std::string& task) {
    const PaperRow* r = paper_row(row_id);
    const int t = task_index(task);
    if (!r || t < 0 || std::isnan(r->v[t][0])) return std::nullopt;
    PaperEntry e;
    e.rise = PaperCell{r->v[t][0], r->v[t][1]};
    e.end = PaperCell{r->v[t][2], r->v[t][3]};
    return e;
}

std::string paper_label(const std::string& row_id) {
    const PaperRow* r = paper_row(row_id);
    return r ? r->label : row_id;
}

std::vector<SweepRow> sweep_rows(const PlanConfig& cfg) {
    const std::string P = std::to_string(cfg.threads);
    const std::string par = "--threads " + P + " --realtime-equivalent";
    std::vector<SweepRow> all;
    auto add = [&](const std::string& id, const std::string& label, const std::string& algo, const std::string& flags) {
        all.push_back({id, label, algo, flags, paper_tasks(id), true, -1, false});
    };
    add("sarsa", "SARSA(λ)", "sarsa", "");
    add("dyna", "Parallel DYNA (" + P + " planning thread" + (cfg.threads == 1 ? "" : "s") + "; paper 14)", "dyna", par);
    add("llfqi", "Parallel locally linear FQI (" + P + " evaluator" + (cfg.threads == 1 ? "" : "s") + "; paper 14)",
        "llfqi", par);
    add("dyna-single", "Single threaded DYNA", "dyna", "--single-threaded --realtime-equivalent");
    if (cfg.sogp_available) add("sogp", "SOGP model", "dyna", par + " --model sogp");
    add("dyna-mean", "Deterministic LWR model", "dyna", par + " --readout mean");
    add("dyna-current", "Current start states", "dyna", par + " --start current");
    add("dyna-random", "Random start states", "dyna", par + " --start random");
    add("dyna-known", "Known reward function", "dyna", par + " --known-reward");
    for (int perfect = 0; perfect < 2; ++perfect)
        for (long k : cfg.fig6_k) {
            SweepRow r;
            r.id = std::string(perfect ? "fig6-perfect-K" : "fig6-lwr-K") + std::to_string(k);
            r.label = std::string("Figure 6, ") + (perfect ? "perfect" : "learned") + " model, K = " + std::to_string(k);
            r.algo = "dyna";
            r.flags = "--threads 1 --lockstep " + std::to_string(k) + (perfect ? " --perfect-model" : "");
            r.tasks = {"pendulum", "cartdoublepole"};
            r.table2 = false;
            r.fig6_k = k;
            r.fig6_perfect = perfect != 0;
            all.push_back(r);
        }
    std::vector<SweepRow> out;
    for (SweepRow& r : all) {
        if (!cfg.rows.empty()) {
            bool want = false;
            for (const std::string& w : cfg.rows)
                want = want || w == r.id || (w == "fig6" && !r.table2) || (w == "table2" && r.table2);
            if (!want) continue;
        }
        if (!cfg.tasks.empty()) {
            std::vector<std::string> t;
            for (const std::string& x : r.tasks)
                if (std::find(cfg.tasks.begin(), cfg.tasks.end(), x) != cfg.tasks.end()) t.push_back(x);
            r.tasks = t;
        }
        if (!r.tasks.empty()) out.push_back(r);
    }
    return out;
}

std::vector<PlannedRun> plan_runs(const PlanConfig& cfg) {
    struct Cell {
        const SweepRow* row;
        std::string task;
        int runs;
    };
    const std::vector<SweepRow> rows = sweep_rows(cfg);
    std::vector<Cell> cells;
    int most = 0;
    for (const SweepRow& row : rows) {
        const int runs = row.table2 ? cfg.runs : cfg.fig6_runs.value_or(cfg.runs);
        most = std::max(most, runs);
        for (const std::string& column : row.tasks)
            cells.push_back({&row, column == "twolink" ? cfg.twolink_task : column, runs});
    }
    std::vector<PlannedRun> out;
    for (int i = 0; i < most; ++i) {
        for (const Cell& cell : cells) {
            if (i >= cell.runs) continue;
            const SweepRow& row = *cell.row;
            const std::string& task = cell.task;
            PlannedRun r;
            r.row = row.id;
            r.task = task;
            r.seed = cfg.seed + static_cast<uint64_t>(i);
            const std::string folder = cfg.dir + "/" + row.id + "/" + task;
            r.stem = folder + "/seed-" + std::to_string(r.seed);
            std::string c = "[ -e " + shq(r.stem + ".json") + " ] || { mkdir -p " + shq(folder) + " && " + shq(cfg.bin) +
                            " run --task " + task + " --algo " + row.algo + (row.flags.empty() ? "" : " " + row.flags) +
                            " --runs 1 --seed " + std::to_string(r.seed) + " --quiet";
            const auto by_row = cfg.max_time_by_row.find(row.id);
            std::optional<double> mt =
                by_row != cfg.max_time_by_row.end() ? std::optional<double>(by_row->second) : cfg.max_time_s;
            if (mt && std::isnan(*mt)) mt.reset();  // ROW=default
            const bool calibrates = row.flags.find("--realtime-equivalent") != std::string::npos;
            if (calibrates) {
                const TaskSettings* ts = find_task_settings(task);
                r.wall_guess_s = mt ? *mt : ts ? ts->default_max_time_s : 0;
                if (row.algo == "dyna" && cfg.calibrate == PlanConfig::Calibration::lockstep_run) {
                    c += " --calibrate lockstep-run --calibration-file " + shq(folder + "/calibration.txt");
                    if (i == 0) r.wall_guess_s *= 2;  // its calibration is one more run
                }
            }
            if (mt) {
                char b[32];
                std::snprintf(b, sizeof b, "%g", *mt);
                c += std::string(" --max-time ") + b;
            }
            c += " --json " + shq(r.stem + ".json.part") + " --csv " + shq(r.stem + ".csv.part") + " > " +
                 shq(r.stem + ".log") + " 2>&1 && mv " + shq(r.stem + ".csv.part") + " " + shq(r.stem + ".csv") +
                 " && mv " + shq(r.stem + ".json.part") + " " + shq(r.stem + ".json") + "; }";
            r.command = c;
            out.push_back(r);
        }
    }
    return out;
}

std::optional<double> json_number(const std::string& text, const std::string& key) {
    const std::string k = "\"" + key + "\":";
    std::size_t pos = text.find(k);
    if (pos == std::string::npos) return std::nullopt;
    pos += k.size();
    while (pos < text.size() && text[pos] == ' ') ++pos;
    const char* b = text.c_str() + pos;
    char* e = nullptr;
    const double v = std::strtod(b, &e);
    if (e == b) return std::nullopt;  // null or not a number
    // JSON has no inf or nan (learn run writes null), and strtod would read them: a hand-edited
    // or damaged file must not turn a cell's K or elapsed time into nan.
    if (!std::isfinite(v)) return std::nullopt;
    return v;
}

bool parse_curve_csv(const std::string& text, std::vector<learner::CurvePoint>& out) {
    std::istringstream in(text);
    std::string line;
    bool header = true;
    while (std::getline(in, line)) {
        if (line.empty()) continue;
        if (header) {
            header = false;
            if (line.rfind("task,", 0) == 0) continue;
        }
        // task,algo,run,sim_time_s,test_return
        std::size_t c = 0, p = 0;
        for (int i = 0; i < 3; ++i) {
            p = line.find(',', c);
            if (p == std::string::npos) return false;
            c = p + 1;
        }
        const char* s = line.c_str() + c;
        char* e = nullptr;
        const double t = std::strtod(s, &e);
        if (e == s || *e != ',') return false;
        const char* s2 = e + 1;
        char* e2 = nullptr;
        const double r = std::strtod(s2, &e2);
        if (e2 == s2 || !std::isfinite(t) || !std::isfinite(r)) return false;
        // The rise time and the Figure 7 band search the curve by time: one run's test trials only.
        if (!out.empty() && t < out.back().sim_time_s) return false;
        out.push_back({t, r});
    }
    return true;
}

bool write_whole_file(const std::string& path, const std::string& text) {
    std::ofstream o(path, std::ios::binary);
    o << text;
    o.close();  // a full disk may show only here
    return !o.fail();
}

namespace {

// Why `js` is not the result `learn run --runs 1 --json` wrote for `task` ("" if it is): it writes
// one array, whole, so a cut-off file lacks its closing bracket.
std::string result_json_problem(const std::string& js, const std::string& task) {
    const std::size_t first = js.find_first_not_of(" \t\r\n");
    const std::size_t last = js.find_last_not_of(" \t\r\n");
    if (first == std::string::npos) return "empty";
    if (js[first] != '[') return "not the JSON of `learn run --json`";
    if (js[last] != ']') return "truncated: no closing ']'";
    if (js.find("\"task\": \"" + task + "\"") == std::string::npos)
        return "not a run of its folder's task '" + task + "'";
    for (const char* key : {"wall_s", "max_time_s"})
        if (!json_number(js, key)) return std::string("no number for \"") + key + "\"";
    return {};
}

// Why `cs` is not a whole curve ("" if it is), parsed into `curve`. `learn run` ends every line,
// so a file cut off mid-line shows by its last line.
std::string curve_csv_problem(const std::string& cs, std::vector<learner::CurvePoint>& curve) {
    if (cs.empty()) return "empty";
    if (cs.back() != '\n') return "truncated: its last line has no end";
    if (!parse_curve_csv(cs, curve)) return "a malformed line, or a time before the one above it";
    return {};
}

// "seed-<S>" with S all digits: the plan's names (a copy such as seed-1.bak.json is not a run).
bool seed_of(const std::string& stem, uint64_t& seed) {
    const std::string digits = stem.substr(5);
    if (digits.empty() || digits.find_first_not_of("0123456789") != std::string::npos) return false;
    errno = 0;
    seed = std::strtoull(digits.c_str(), nullptr, 10);
    return errno == 0;
}

// One result, seed-<S>.json and its .csv, into r (r.task already set: the json must be its run);
// false, and the file at fault with the reason in why, if it is not a finished run's result.
bool read_result(const fs::path& jf, RunFile& r, UnreadableResult& why) {
    auto bad = [&](const fs::path& file, const std::string& reason) {
        why = {file.string(), reason};
        return false;
    };
    if (!seed_of(jf.stem().string(), r.seed)) return bad(jf, "not named seed-<number>.json");
    std::string js, cs, err;
    const std::string json_why =
        boards::read_text_file(jf.string(), js, err) ? result_json_problem(js, r.task) : "not a readable file";
    if (!json_why.empty()) return bad(jf, json_why);
    fs::path cf = jf;
    cf.replace_extension(".csv");
    const std::string csv_why =
        boards::read_text_file(cf.string(), cs, err) ? curve_csv_problem(cs, r.curve) : "missing or not a readable file";
    if (!csv_why.empty()) return bad(cf, csv_why);
    r.wall_s = *json_number(js, "wall_s");
    r.max_time_s = *json_number(js, "max_time_s");
    r.k = json_number(js, "k_chosen");
    if (!r.k) r.k = json_number(js, "k_per_step");
    return true;
}

}  // namespace

std::vector<RunFile> load_results(const std::string& dir, std::vector<UnreadableResult>* unreadable) {
    std::vector<RunFile> out;
    std::error_code ec;
    std::vector<fs::path> files;
    for (const auto& row : fs::directory_iterator(dir, ec)) {
        if (!row.is_directory()) continue;
        for (const auto& task : fs::directory_iterator(row.path(), ec)) {
            if (!task.is_directory()) continue;
            for (const auto& f : fs::directory_iterator(task.path(), ec)) {
                const std::string name = f.path().filename().string();
                if (name.rfind("seed-", 0) == 0 && f.path().extension() == ".json") files.push_back(f.path());
            }
        }
    }
    std::sort(files.begin(), files.end());
    for (const fs::path& jf : files) {
        RunFile r;
        r.row = jf.parent_path().parent_path().filename().string();
        r.task = jf.parent_path().filename().string();
        UnreadableResult why;
        if (read_result(jf, r, why)) out.push_back(std::move(r));
        else if (unreadable) unreadable->push_back(why);
    }
    return out;
}

RunState run_state(const PlannedRun& r, UnreadableResult* why) {
    std::error_code ec;
    // `learn run` writes the .json last (the line's second mv), so without it nothing finished.
    if (!fs::exists(r.stem + ".json", ec)) return RunState::Absent;
    RunFile f;
    f.task = r.task;
    UnreadableResult ignored;
    return read_result(r.stem + ".json", f, why ? *why : ignored) ? RunState::Finished : RunState::Damaged;
}

CellStats cell_stats(const std::vector<RunFile>& runs, const std::string& row, const std::string& task) {
    CellStats c;
    const TaskSettings* ts = find_task_settings(task);
    std::vector<double> rises, ends, ks;
    for (const RunFile& r : runs) {
        if (r.row != row || r.task != task) continue;
        ++c.runs;
        c.wall_s += r.wall_s;
        c.max_time_s = std::max(c.max_time_s, r.max_time_s);
        if (r.k) ks.push_back(*r.k);
        if (ts) {
            const auto rt = learner::rise_time(r.curve, ts->rise_threshold);
            if (rt) rises.push_back(*rt);
        }
        const auto e = learner::end_performance(r.curve);
        if (e) ends.push_back(*e);
    }
    c.reached = static_cast<int>(rises.size());
    c.rise = learner::mean_ci95(rises);
    c.end = learner::mean_ci95(ends);
    if (!ks.empty()) c.k_mean = learner::mean_ci95(ks).mean;
    return c;
}

bool ci_overlap(double m1, double c1, double m2, double c2) noexcept {
    return m1 - c1 <= m2 + c2 && m2 - c2 <= m1 + c1;
}

std::string table2_markdown(const std::vector<RunFile>& runs, const ReportMeta& meta) {
    std::ostringstream o;
    o << "## Table II, Figure 6 and Figure 7 (generated by `learn report`; issue 5)\n\n";
    if (!meta.title_note.empty()) o << "**" << meta.title_note << "**\n\n";
    if (!meta.command.empty()) o << "Produced by: `" << meta.command << "`\n\n";
    int total = 0;
    double wall = 0;
    for (const RunFile& r : runs) {
        ++total;
        wall += r.wall_s;
    }
    o << "Runs merged: " << total << "; summed run wall time " << fmt(wall) << " s";
    if (meta.elapsed_wall_s) o << "; sweep elapsed wall time " << fmt(*meta.elapsed_wall_s) << " s";
    if (meta.cores > 0) o << " on " << meta.cores << " cores";
    o << ".\n\n";
    if (!meta.not_merged.empty()) {
        // A reader must know a cell is short of runs, and the sweep's user which runs to redo.
        o << "Not merged, unreadable (not counted as runs):";
        for (std::size_t i = 0; i < meta.not_merged.size(); ++i) o << (i ? ", `" : " `") << meta.not_merged[i] << "`";
        o << ".\n\n";
    }
    o << "Each cell: **ours** mean (95 % CI half-width) · paper mean (CI). ✗ marks a cell where our CI and "
         "the paper's do not overlap (✗⁺: and ours is the better side, a shorter rise or a higher end performance); `[r/n]` after a rise time: only r of our n runs passed the threshold "
         "(the mean is over those r; a run that never passed is not counted, so such a rise time is "
         "optimistic). A CI of 0 means one run. Thresholds and statistics: the section \"How learning "
         "experiments are measured\" above (learner/statistics.hpp, task_settings.cpp).\n\n";
    o << "| row |";
    std::vector<std::string> tasks;  // the task that fills each column
    for (const std::string& column : kTable2Tasks) tasks.push_back(column_task(runs, column));
    const char* names[] = {"pendulum swing-up", "two-link manipulator", "cart-double-pole", "cart-pole swing-up"};
    for (std::size_t i = 0; i < tasks.size(); ++i) {
        // A column filled by another task than its own (two-link: twolink-grl) names that task.
        const std::string n = names[i] + (tasks[i] != kTable2Tasks[i] ? " (`" + tasks[i] + "`)" : std::string());
        o << " " << n << " rise (s) | " << n << " end perf |";
    }
    o << "\n|---|";
    for (int i = 0; i < 4; ++i) o << "---|---|";
    o << "\n";
    std::vector<std::string> ids;
    std::map<std::string, std::string> labels;
    PlanConfig all_cfg;
    all_cfg.sogp_available = true;
    all_cfg.fig6_k.clear();
    for (const SweepRow& r : sweep_rows(all_cfg)) {
        ids.push_back(r.id);
        labels[r.id] = r.id == "dyna" || r.id == "llfqi" ? paper_label(r.id) : r.label;
    }
    for (const std::string& id : ids) {
        bool any = false;
        for (const RunFile& r : runs) any = any || r.row == id;
        std::string label = labels[id];
        if (id == "dyna" || id == "llfqi") {
            // Our thread count from the run logs is not in the JSON; say what the plan does.
            label += " (paper: 14 threads; ours: the plan's `--threads`, see the note)";
        }
        o << "| " << label << (any ? "" : " (not run)") << " |";
        for (const std::string& task : tasks) {
            const auto paper = paper_value(id, task);
            const CellStats c = cell_stats(runs, id, task);
            for (int col = 0; col < 2; ++col) {
                std::string cell;
                const learner::MeanCI& m = col == 0 ? c.rise : c.end;
                const bool have = col == 0 ? c.reached > 0 : c.runs > 0;
                if (have) {
                    cell = "**" + fmt(m.mean) + " (" + fmt_ci(m.ci95) + ")**";
                    if (col == 0 && c.reached < c.runs)
                        cell += " [" + std::to_string(c.reached) + "/" + std::to_string(c.runs) + "]";
                } else if (col == 0 && c.runs > 0) {
                    cell = "**not reached [0/" + std::to_string(c.runs) + "]**";
                } else {
                    cell = "—";
                }
                if (paper) {
                    const PaperCell& pc = col == 0 ? *paper->rise : *paper->end;
                    cell += " · " + fmt(pc.mean) + " (" + fmt_ci(pc.ci) + ")";
                    if (have && !ci_overlap(m.mean, m.ci95, pc.mean, pc.ci)) {
                        // Better: a shorter rise, a higher end performance.
                        const bool better = col == 0 ? m.mean < pc.mean : m.mean > pc.mean;
                        cell += better ? " ✗⁺" : " ✗";
                    }
                    if (col == 0 && !have && c.runs > 0) cell += " ✗";
                }
                o << " " << cell << " |";
            }
        }
        o << "\n";
    }
    // PILCO: an external reference, quoted.
    o << "| " << paper_label("pilco") << " |";
    for (const std::string& task : kTable2Tasks) {
        const auto p = paper_value("pilco", task);
        if (p)
            o << " " << fmt(p->rise->mean) << " (" << fmt_ci(p->rise->ci) << ") | " << fmt(p->end->mean) << " ("
              << fmt_ci(p->end->ci) << ") |";
        else
            o << " — | — |";
    }
    o << "\n\n*PILCO: averaged over 10 successful runs (the paper's footnote); not run by us.\n\n";

    // Details: runs, budget, K, wall per cell.
    o << "Per cell: runs, largest simulated-time budget (`--max-time`), mean K per control step chosen "
         "(real-time-equivalent rows), summed wall time.\n\n| row | task | runs | max time (s) | K | wall (s) |\n"
         "|---|---|---|---|---|---|\n";
    std::vector<std::pair<std::string, std::string>> cells;
    for (const RunFile& r : runs)
        if (std::find(cells.begin(), cells.end(), std::make_pair(r.row, r.task)) == cells.end())
            cells.emplace_back(r.row, r.task);
    for (const auto& [row, task] : cells) {
        const CellStats c = cell_stats(runs, row, task);
        o << "| " << row << " | " << task << " | " << c.runs << " | " << fmt(c.max_time_s) << " | "
          << (c.k_mean ? fmt(*c.k_mean) : std::string("—")) << " | " << fmt(c.wall_s) << " |\n";
    }
    o << "\n";
    for (const std::string& png : meta.figures)
        o << "![" << (png.find("fig6") != std::string::npos ? "Figure 6: rise time against K" : "Figure 7: " + png) << "]("
          << meta.figures_rel << "/" << png << ")\n";
    return o.str();
}

std::string replace_marked(const std::string& doc, const std::string& section) {
    const std::string b = kBeginMarker, e = kEndMarker;
    const std::size_t pb = doc.find(b);
    const std::size_t pe = pb == std::string::npos ? std::string::npos : doc.find(e, pb + b.size());
    std::string body = section;
    if (body.empty() || body.back() != '\n') body += '\n';
    if (pb != std::string::npos && pe != std::string::npos)
        return doc.substr(0, pb + b.size()) + "\n" + body + doc.substr(pe);
    std::string out = doc;
    if (!out.empty() && out.back() != '\n') out += '\n';
    return out + "\n" + b + "\n" + body + e + "\n";
}

std::string marker_problem(const std::string& doc) {
    auto count = [&](const std::string& m) {
        int n = 0;
        for (std::size_t p = doc.find(m); p != std::string::npos; p = doc.find(m, p + m.size())) ++n;
        return n;
    };
    const int b = count(kBeginMarker), e = count(kEndMarker);
    if (b == 0 && e == 0) return {};
    if (b == 1 && e == 1 && doc.find(kBeginMarker) < doc.find(kEndMarker)) return {};
    return std::string("needs no markers or one ") + kBeginMarker + " before one " + kEndMarker + " (it has " +
           std::to_string(b) + " begin, " + std::to_string(e) + " end)";
}

std::vector<BandPoint> curve_band(const std::vector<const RunFile*>& runs, int points) {
    std::vector<BandPoint> out;
    if (runs.empty() || points < 2) return out;
    double t0 = 0, t1 = INFINITY;
    for (const RunFile* r : runs) {
        if (r->curve.empty()) return out;
        t0 = std::max(t0, r->curve.front().sim_time_s);
        t1 = std::min(t1, r->curve.back().sim_time_s);
    }
    if (!(t0 > 0) || !(t1 >= t0)) return out;
    for (int i = 0; i < points; ++i) {
        const double t = t1 > t0 ? t0 * std::pow(t1 / t0, double(i) / (points - 1)) : t0;
        std::vector<double> v;
        for (const RunFile* r : runs) {
            // Last test trial at or before t (the curve is sorted by time).
            auto it = std::upper_bound(r->curve.begin(), r->curve.end(), t * (1 + 1e-12),
                                       [](double x, const learner::CurvePoint& p) { return x < p.sim_time_s; });
            v.push_back(std::prev(it)->test_return);
        }
        const learner::MeanCI m = learner::mean_ci95(v);
        out.push_back({t, m.mean, m.mean - m.ci95, m.mean + m.ci95});
        if (t1 == t0) break;
    }
    return out;
}

Figures write_figures(const std::vector<RunFile>& runs, const std::string& data_dir, const std::string& fig_dir) {
    Figures out;
    const char* head = "set terminal pngcairo size 900,600 enhanced font 'Sans,11'\n";
    // gnuplot opens its output before it plots, so it draws into a .part file renamed over the PNG
    // only once it succeeded: a failed plot leaves the previous figure whole and no .part behind.
    auto gnuplot = [&](const std::string& what, const std::string& script_path, const std::string& script,
                       const std::string& png) {
        const std::string target = fig_dir + "/" + png, part = target + ".part", err = script_path + ".err";
        if (!write_whole_file(script_path, head + ("set output " + shq(part) + "\n") + script)) {
            out.failed.push_back(what + ": cannot write " + script_path);
            return;
        }
        const int status = std::system(("gnuplot " + shq(script_path) + " 2>" + shq(err)).c_str());
        std::error_code ec;
        if (status == 0) fs::rename(part, target, ec);
        if (status != 0 || ec) {
            fs::remove(part, ec);
            out.failed.push_back(what + ": gnuplot failed on " + script_path + " (its messages: " + err + ")");
            return;
        }
        out.made.push_back(png);
    };
    // A data file cut short by a full disk would plot a wrong figure, not fail. The first such
    // error ends the figures: the disk fails the others too.
    auto data = [&](const std::string& what, const std::string& path, const std::string& text) {
        const bool ok = write_whole_file(path, text);
        if (!ok) out.failed.push_back(what + ": cannot write " + path);
        return ok;
    };

    // ---- Figure 6 ----
    {
        std::string plot;
        const char* series[][3] = {{"pendulum", "0", "pendulum, learned model"},
                                   {"pendulum", "1", "pendulum, perfect model"},
                                   {"cartdoublepole", "0", "cart-double-pole, learned model"},
                                   {"cartdoublepole", "1", "cart-double-pole, perfect model"}};
        for (const auto& s : series) {
            std::map<long, std::pair<std::string, bool>> pts;
            for (const RunFile& r : runs) {
                const std::string pre = std::string(s[1][0] == '1' ? "fig6-perfect-K" : "fig6-lwr-K");
                if (r.task != s[0] || r.row.rfind(pre, 0) != 0) continue;
                pts[std::atol(r.row.substr(pre.size()).c_str())] = {r.row, true};
            }
            std::ostringstream d;
            int rows = 0;
            for (const auto& [k, rr] : pts) {
                const CellStats c = cell_stats(runs, rr.first, s[0]);
                if (c.reached == 0) continue;
                d << k << " " << c.rise.mean << " " << c.rise.ci95 << " " << c.reached << " " << c.runs << "\n";
                ++rows;
            }
            if (!rows) continue;
            const std::string f = data_dir + "/fig6-" + s[0] + (s[1][0] == '1' ? "-perfect" : "-lwr") + ".dat";
            if (!data("Figure 6", f, d.str())) return out;
            plot += std::string(plot.empty() ? "plot " : ", ") + shq(f) + " u 1:2:3 w yerrorlines lw 2 lc " +
                    (std::string(s[0]) == "pendulum" ? "rgb 'black'" : "rgb 'dark-red'") + " dt " +
                    (s[1][0] == '1' ? "2" : "1") + " pt 7 title '" + s[2] + "'";
        }
        if (plot.empty()) {
            out.notes.push_back("Figure 6: no fig6-* runs with a reached threshold");
        } else {
            std::ostringstream g;
            g << "set logscale x\nset logscale y\nset grid\nset key bottom left\nset xrange [50:40000]\n"
              << "set xlabel 'updates per control step K'\nset ylabel 'rise time (s)'\n"
              << "set title 'Figure 6: rise time against K (mean, 95% CI). Dotted: the paper''s K for 1-16 threads "
                 "(cart-double-pole)' font 'Sans,10'\n";
            const double kp[] = {1500, 3000, 6000, 12000, 1500 * 13.3};
            const char* kl[] = {"1", "2", "4", "8", "16"};
            for (int j = 0; j < 5; ++j)
                g << "set arrow from " << kp[j] << ", graph 0 to " << kp[j]
                  << ", graph 1 nohead dt 3 lc rgb 'gray40'\nset label '" << kl[j] << "' at " << kp[j]
                  << ", graph 0.97 offset 0.3,0 font 'Sans,9'\n";
            g << plot << "\n";
            gnuplot("Figure 6", data_dir + "/fig6.gp", g.str(), "table2-fig6.png");
        }
    }
    // ---- Figure 7 ----
    for (const std::string& column : kTable2Tasks) {
        const std::string task = column_task(runs, column);
        std::string plot;
        double ymin = INFINITY, ymax = -INFINITY;  // of the means: a 2-run band (t = 12.7) would swamp the plot
        const char* colors[] = {"rgb '#1f77b4'", "rgb '#d62728'", "rgb '#2ca02c'", "rgb '#9467bd'"};
        const char* titles[] = {"SARSA(λ)", "DYNA (parallel)", "LLFQI (parallel)", "DYNA (single-threaded)"};
        for (int j = 0; j < 4; ++j) {
            std::vector<const RunFile*> rs;
            for (const RunFile& r : runs)
                if (r.row == kFig7Rows[j] && r.task == task) rs.push_back(&r);
            const std::vector<BandPoint> band = curve_band(rs);
            if (band.empty()) continue;
            const std::string f = data_dir + "/fig7-" + task + "-" + kFig7Rows[j] + ".dat";
            std::ostringstream d;
            for (const BandPoint& b : band) {
                d << b.t << " " << b.mean << " " << b.lo << " " << b.hi << "\n";
                ymin = std::min(ymin, b.mean);
                ymax = std::max(ymax, b.mean);
            }
            if (!data("Figure 7 " + task, f, d.str())) return out;
            plot += std::string(plot.empty() ? "plot " : ", ") + shq(f) +
                    " u 1:3:4 w filledcurves fs transparent solid 0.2 noborder lc " + colors[j] + " notitle, " +
                    shq(f) + " u 1:2 w lines lw 2 lc " + colors[j] + " title '" + titles[j] + " (n=" +
                    std::to_string(rs.size()) + ")'";
        }
        if (plot.empty()) {
            out.notes.push_back("Figure 7 " + task + ": no runs of sarsa/dyna/llfqi/dyna-single");
            continue;
        }
        const TaskSettings* ts = find_task_settings(task);
        std::ostringstream g;
        g << "set logscale x 2\nset grid\nset key bottom right\nset xlabel 'simulated learning time (s)'\n"
          << "set ylabel 'test-trial cumulative reward'\nset title 'Figure 7: " << task
          << " (mean and 95% band over runs; horizontal line: rise threshold)'\n";
        if (ts) {
            ymin = std::min(ymin, ts->rise_threshold);
            ymax = std::max(ymax, ts->rise_threshold);
        }
        const double pad = 0.15 * std::max(1.0, ymax - ymin);
        g << "set yrange [" << ymin - pad << ":" << ymax + pad << "]\n";
        if (ts) g << "set arrow from graph 0, first " << ts->rise_threshold << " to graph 1, first "
                  << ts->rise_threshold << " nohead dt 2 lc rgb 'black'\n";
        g << plot << "\n";
        gnuplot("Figure 7 " + task, data_dir + "/fig7-" + task + ".gp", g.str(), "table2-fig7-" + task + ".png");
    }
    return out;
}

}  // namespace rtdyna::fw::learn
