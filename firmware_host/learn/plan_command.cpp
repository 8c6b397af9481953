// `learn plan`: the Table II / Figure 6 / Figure 7 sweep as one shell command per line (one run of
// one (row, task, seed) each), for GNU parallel locally or across hosts, or a Slurm array.
// `learn report DIR`: merges the result files into Table II (docs/RESULTS.md, between markers)
// and the figures (docs/figures/*.png).
#include "firmware_host/learn/plan_command.hpp"

#include <CLI/CLI.hpp>

#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "boards/text_file.hpp"
#include "firmware_host/common/output_file.hpp"
#include "firmware_host/learn/choice.hpp"
#include "firmware_host/learn/commands.hpp"
#include "firmware_host/learn/report_core.hpp"

namespace rtdyna::fw::learn {
namespace {

struct PlanOpts {
    PlanConfig cfg;
    // Not given: all rows, the four tasks, the task's budgets, PlanConfig's K, this binary. Given
    // empty is an error, not that default (see split).
    std::optional<std::string> rows, tasks, max_time, fig6_k, bin;
    std::string twolink_reward = "grl";
    std::string calibrate = "lockstep-run";
    bool all = false, progress = false, count = false;
    int jobs = 1;
} po;

struct ReportOpts {
    std::string dir;
    std::string md = "docs/RESULTS.md";
    std::string figures = "docs/figures";
    std::string note, command;
    std::optional<std::string> notes_file;
    std::optional<double> elapsed;
    std::optional<int> cores;  // default: this machine's
    bool no_md = false;
} ro;

CLI::App* g_app = nullptr;

// The items of a comma-separated flag value, "" on success. An empty value or item is an error,
// not "all" or "default": `--rows "$ROWS"` with ROWS unset must not plan the whole sweep.
std::string split(const char* flag, const std::string& s, std::vector<std::string>& out) {
    if (s.empty() || s.front() == ',' || s.back() == ',' || s.find(",,") != std::string::npos)
        return std::string(flag) + " needs comma-separated items, none empty (got '" + s + "')";
    out.clear();
    std::string cur;
    std::istringstream in(s);
    while (std::getline(in, cur, ',')) out.push_back(cur);
    return {};
}

std::string self_exe() {
    char b[4096];
    const ssize_t n = readlink("/proc/self/exe", b, sizeof b - 1);
    if (n <= 0) return "learn";
    b[n] = 0;
    return b;
}

int fail(const char* cmd, const std::string& msg) {
    std::fprintf(stderr, "learn %s: %s\n", cmd, msg.c_str());
    return 2;
}

std::string duration(double s) {
    char b[48];
    if (s >= 3600) std::snprintf(b, sizeof b, "%.1f h", s / 3600);
    else if (s >= 60) std::snprintf(b, sizeof b, "%.0f min", s / 60);
    else std::snprintf(b, sizeof b, "%.0f s", s);
    return b;
}

// --max-time's items into c: SECONDS for every row, ROW=SECONDS or ROW=default (NAN: the task's
// budget), each at most once (a second one would silently win).
std::string parse_max_time(const std::string& text, PlanConfig& c) {
    std::vector<std::string> items;
    if (std::string e = split("--max-time", text, items); !e.empty()) return e;
    for (const std::string& item : items) {
        const std::size_t eq = item.find('=');
        const std::string row = eq == std::string::npos ? std::string() : item.substr(0, eq);
        const std::string v = eq == std::string::npos ? item : item.substr(eq + 1);
        if (eq == std::string::npos ? c.max_time_s.has_value() : c.max_time_by_row.count(row) > 0)
            return "--max-time gives " + (eq == std::string::npos ? std::string("SECONDS") : "row '" + row + "'") +
                   " twice";
        if (eq != std::string::npos && v == "default") {
            c.max_time_by_row[row] = NAN;
            continue;
        }
        char* e = nullptr;
        const double x = std::strtod(v.c_str(), &e);
        if (v.empty() || *e != 0 || !(x > 0) || !std::isfinite(x))
            return "--max-time item '" + item + "' is not SECONDS or ROW=SECONDS with SECONDS > 0";
        if (eq == std::string::npos) c.max_time_s = x;
        else c.max_time_by_row[row] = x;
    }
    return {};
}

// --fig6-k's K values: each a row of its own (fig6-lwr-K<k>), so >= 1 (a log axis; --rows knows
// no K0) and each once (twice would print every run of the row twice, into the same files).
std::string parse_fig6_k(const std::string& text, std::vector<long>& k) {
    std::string err;
    if (!parse_ints(text, k, err)) return "--fig6-k: " + err;
    for (std::size_t i = 0; i < k.size(); ++i) {
        if (k[i] < 1) return "--fig6-k values must be >= 1 (got " + std::to_string(k[i]) + ")";
        if (std::find(k.begin(), k.begin() + static_cast<long>(i), k[i]) != k.begin() + static_cast<long>(i))
            return "--fig6-k lists K " + std::to_string(k[i]) + " twice";
    }
    return {};
}

// A path the plan's lines use: one line per run, so no newline in it; not empty (an empty --dir
// put every run under /).
std::string check_line_path(const char* flag, const std::string& path) {
    if (path.empty()) return std::string(flag) + " is empty";
    if (path.find('\n') != std::string::npos)
        return std::string(flag) + " contains a newline (the plan is one line per run)";
    return {};
}

// A result that is not a finished run's, on stderr. Its line does nothing while its .json is
// there (the line's guard), so the message says how to run it again.
void name_unreadable(const char* command, const UnreadableResult& u, const char* what_happens) {
    const std::string stem = std::filesystem::path(u.file).replace_extension().string();
    std::fprintf(stderr,
                 "learn %s: damaged result %s: %s; %s (remove %s.json and %s.csv for `learn plan` to run it "
                 "again)\n",
                 command, u.file.c_str(), u.why.c_str(), what_happens, stem.c_str(), stem.c_str());
}

int plan_command() {
    PlanConfig& c = po.cfg;
    namespace fs = std::filesystem;
    std::error_code ec;
    if (std::string e = check_line_path("--dir", c.dir); !e.empty()) return fail("plan", e);
    if (fs::exists(c.dir, ec) && !fs::is_directory(c.dir, ec))
        return fail("plan", "--dir '" + c.dir + "' is not a folder");
    if (po.bin) {
        if (std::string e = check_line_path("--bin", *po.bin); !e.empty()) return fail("plan", e);
        c.bin = *po.bin;
    } else {
        c.bin = self_exe();
    }
    if (const std::string e = check_run_range(1, c.runs); !e.empty()) return fail("plan", e);
    if (c.fig6_runs && *c.fig6_runs < 1)
        return fail("plan", "--fig6-runs must be >= 1 (got " + std::to_string(*c.fig6_runs) + ")");
    if (c.threads < 1) return fail("plan", "--threads must be >= 1");
    if (po.jobs < 1) return fail("plan", "--jobs must be >= 1");
    using Cal = PlanConfig::Calibration;
    constexpr Choice<Cal> kCalibrations[] = {{"lockstep-run", Cal::lockstep_run}, {"random-model", Cal::random_model}};
    if (std::string e = choose("--calibrate", po.calibrate, kCalibrations, c.calibrate); !e.empty())
        return fail("plan", e + "; realtime-run needs the machine to itself, not a sweep's other jobs");
    if (po.max_time)
        if (std::string e = parse_max_time(*po.max_time, c); !e.empty()) return fail("plan", e);
    if (po.rows)
        if (std::string e = split("--rows", *po.rows, c.rows); !e.empty()) return fail("plan", e);
    if (po.tasks)
        if (std::string e = split("--tasks", *po.tasks, c.tasks); !e.empty()) return fail("plan", e);
    if (po.twolink_reward == "grl") c.twolink_task = kTwolinkGrl;
    else if (po.twolink_reward == "printed") c.twolink_task = "twolink";
    else return fail("plan", "--twolink-reward must be grl or printed, not '" + po.twolink_reward + "'");
    for (const std::string& t : c.tasks)
        if (std::find(kTable2Tasks.begin(), kTable2Tasks.end(), t) == kTable2Tasks.end())
            return fail("plan", "unknown task '" + t + "' (Table II has pendulum, twolink, cartdoublepole, cartpole)");
    if (po.fig6_k)
        if (std::string e = parse_fig6_k(*po.fig6_k, c.fig6_k); !e.empty()) return fail("plan", e);
    if (g_app) {
        for (CLI::App* sub : g_app->get_subcommands([](CLI::App* a) { return a->get_name() == "run"; }))
            c.sogp_available = c.sogp_available || sub->get_option_no_throw("--model") != nullptr;
    }
    {
        PlanConfig full = c;  // every row, to name a bad --rows item
        full.rows.clear();
        full.tasks.clear();
        full.sogp_available = true;
        const std::vector<SweepRow> known_rows = sweep_rows(full);
        for (const auto& [r, _] : c.max_time_by_row) {
            bool known = false;
            for (const SweepRow& s : known_rows) known = known || s.id == r;
            if (!known) return fail("plan", "--max-time names unknown row '" + r + "'");
        }
        for (const std::string& r : c.rows) {
            bool known = r == "fig6" || r == "table2";
            for (const SweepRow& s : known_rows) known = known || s.id == r;
            if (!known) return fail("plan", "unknown row '" + r + "' (see --help; fig6 rows need their K in --fig6-k)");
        }
    }
    const std::vector<PlannedRun> runs = plan_runs(c);
    // An empty plan is a mistake (a sweep of it would run nothing and report an old result).
    if (runs.empty()) return fail("plan", "--rows and --tasks select no cell (Table II's blank cells are not run)");
    // A damaged result is not done, and its line would do nothing while its .json is there: it is
    // named, not printed, and left for the user to look at.
    int done = 0;
    std::vector<RunState> state;
    std::vector<UnreadableResult> damaged;
    for (const PlannedRun& r : runs) {
        UnreadableResult why;
        state.push_back(run_state(r, &why));
        done += state.back() == RunState::Finished;
        if (state.back() == RunState::Damaged) damaged.push_back(why);
    }
    const std::size_t skipped = static_cast<std::size_t>(done) + damaged.size();
    if (po.count) {
        std::printf("%zu\n", po.all ? runs.size() : runs.size() - skipped);
        return 0;
    }
    if (po.progress) {
        // Time left: each run to go costs the mean wall time of its row's finished runs (or of
        // all finished runs), spread over --jobs.
        std::vector<RunFile> res = load_results(c.dir);
        std::map<std::string, std::pair<double, int>> row_wall;
        double all_w = 0;
        int all_n = 0;
        for (const RunFile& r : res) {
            auto& [w, n] = row_wall[r.row + "/" + r.task];
            w += r.wall_s;
            ++n;
            all_w += r.wall_s;
            ++all_n;
        }
        double left = 0;
        bool known = all_n > 0;
        for (std::size_t i = 0; i < runs.size(); ++i) {
            const PlannedRun& r = runs[i];
            if (state[i] != RunState::Absent) continue;  // a damaged result's line does not run
            const auto it = row_wall.find(r.row + "/" + r.task);
            if (it != row_wall.end()) left += it->second.first / it->second.second;
            else left += std::max(r.wall_guess_s, all_n ? all_w / all_n : 0.0);
        }
        const std::string bad =
            damaged.empty() ? "" : ", " + std::to_string(damaged.size()) + " damaged (not done; `learn plan` names them)";
        std::printf("[reproduce] %d/%zu runs done, %zu to go%s, time left %s\n", done, runs.size(),
                    runs.size() - skipped, bad.c_str(),
                    known ? ("~" + duration(left / po.jobs) + " at " + std::to_string(po.jobs) + " jobs").c_str()
                          : "unknown (no run finished yet)");
        return 0;
    }
    for (const UnreadableResult& u : damaged) name_unreadable("plan", u, "not done and not printed");
    for (std::size_t i = 0; i < runs.size(); ++i)
        if (po.all || state[i] == RunState::Absent) std::printf("%s\n", runs[i].command.c_str());
    std::fprintf(stderr, "learn plan: %zu runs, %d already done, %zu damaged, %zu printed\n", runs.size(), done,
                 damaged.size(), po.all ? runs.size() : runs.size() - skipped);
    return 0;
}

// The text of --md (empty if it does not exist yet), or the error. The section goes in by a
// rename from a file beside it, so the folder must take a new file; a file that does not read
// would lose its text outside the markers.
std::string read_md(const std::string& md, std::string& doc) {
    namespace fs = std::filesystem;
    std::error_code ec;
    if (std::string e = output_file_problem(md); !e.empty()) return "--md: " + e;
    doc.clear();
    if (!fs::exists(md, ec)) return {};
    std::string text, err;
    if (!boards::read_text_file(md, text, err)) return "--md '" + md + "' is not a readable file";
    if (std::string e = marker_problem(text); !e.empty()) return "--md '" + md + "': " + e;
    doc = text;
    return {};
}

// A folder the report writes into, made if absent; "" or the error.
std::string writable_folder(const std::string& what, const std::string& path) {
    namespace fs = std::filesystem;
    std::error_code ec;
    if (path.empty()) return what + " is empty";
    fs::create_directories(path, ec);
    if (!fs::is_directory(path, ec))
        return "cannot make " + what + " '" + path + "'" + (ec ? ": " + ec.message() : std::string());
    if (access(path.c_str(), W_OK) != 0) return what + " '" + path + "' is not writable";
    return {};
}

// The markdown file with its section replaced, by rename: a failed write leaves it as it was, and
// no temporary file behind. 1 on failure (a disk error: the options were checked before).
int replace_md(const std::string& md, const std::string& text) {
    namespace fs = std::filesystem;
    const std::string tmp = md + ".tmp";
    std::error_code ec;
    if (write_whole_file(tmp, text)) fs::rename(tmp, md, ec);
    else ec = std::make_error_code(std::errc::io_error);
    if (ec) {
        std::error_code ignored;
        fs::remove(tmp, ignored);
        std::fprintf(stderr, "learn report: cannot replace '%s': %s\n", md.c_str(), ec.message().c_str());
        return 1;
    }
    std::printf("wrote the Table II section of %s\n", md.c_str());
    return 0;
}

// Every option is checked, and the result files read, before a figure or file is made.
int report_command() {
    namespace fs = std::filesystem;
    std::error_code ec;
    if (ro.cores && *ro.cores < 1)
        return fail("report", "--cores must be >= 1 (got " + std::to_string(*ro.cores) + ")");
    if (ro.elapsed && *ro.elapsed < 0) {
        std::ostringstream got;
        got << *ro.elapsed;
        return fail("report", "--elapsed must be >= 0 seconds (got " + got.str() + ")");
    }
    std::string doc, notes;
    if (!ro.no_md)
        if (std::string e = read_md(ro.md, doc); !e.empty()) return fail("report", e);
    if (ro.notes_file) {
        std::string err;
        if (!boards::read_text_file(*ro.notes_file, notes, err))
            return fail("report", "--notes-file '" + *ro.notes_file + "' is not a readable file");
    }
    if (ro.figures.empty()) return fail("report", "--figures is empty");
    if (!fs::is_directory(ro.dir, ec)) return fail("report", "no result folder '" + ro.dir + "'");
    std::vector<UnreadableResult> unreadable;
    const std::vector<RunFile> runs = load_results(ro.dir, &unreadable);
    ReportMeta meta;
    for (const UnreadableResult& u : unreadable) {
        name_unreadable("report", u, "not counted as a run");
        meta.not_merged.push_back(fs::path(u.file).lexically_relative(ro.dir).string());
    }
    if (runs.empty()) return fail("report", "no finished runs in '" + ro.dir + "'");
    const std::string data_dir = ro.dir + "/report";
    if (std::string e = writable_folder("--figures", ro.figures); !e.empty()) return fail("report", e);
    if (std::string e = writable_folder("the figure data folder", data_dir); !e.empty()) return fail("report", e);
    meta.title_note = ro.note;
    meta.command = ro.command;
    meta.elapsed_wall_s = ro.elapsed;
    meta.cores = ro.cores.value_or(static_cast<int>(std::thread::hardware_concurrency()));
    meta.figures_rel = fs::relative(fs::absolute(ro.figures, ec), fs::absolute(fs::path(ro.md).parent_path(), ec), ec)
                           .string();
    if (meta.figures_rel.empty()) meta.figures_rel = ro.figures;
    const Figures figures = write_figures(runs, data_dir, ro.figures);
    meta.figures = figures.made;
    std::string section = table2_markdown(runs, meta);
    if (ro.notes_file) section += "\n" + notes;
    std::printf("%s\n", section.c_str());
    for (const auto& p : figures.made) std::printf("figure: %s/%s\n", ro.figures.c_str(), p.c_str());
    for (const auto& p : figures.notes) std::fprintf(stderr, "learn report: %s\n", p.c_str());
    if (!figures.failed.empty()) {
        // The markdown keeps its figures: its section is replaced only when all were made (the
        // results stay, so a report re-run after the fix costs seconds).
        for (const auto& p : figures.failed) std::fprintf(stderr, "learn report: %s\n", p.c_str());
        if (!ro.no_md) std::fprintf(stderr, "learn report: '%s' left as it was\n", ro.md.c_str());
        return 1;
    }
    return ro.no_md ? 0 : replace_md(ro.md, replace_marked(doc, section));
}

// The exit status, 1 if stdout could not take the output: the plan's lines go to a file that a
// sweep then runs, and a plan cut short by a full disk would drop runs without a word.
int finish(const char* cmd, int rc) {
    if ((std::fflush(stdout) != 0 || std::ferror(stdout)) && rc == 0) {
        std::fprintf(stderr, "learn %s: cannot write the output: %s\n", cmd, std::strerror(errno));
        return 1;
    }
    return rc;
}

}  // namespace

void add_reproduction_commands(CLI::App& app) {
    g_app = &app;
    CLI::App* p = app.add_subcommand(
        "plan", "print the Table II / Figure 6 / Figure 7 sweep, one `learn run` command per line (unfinished runs)");
    p->add_option("--dir", po.cfg.dir, "result folder")->capture_default_str();
    p->add_option("--bin", po.bin, "learn binary the lines call (default: this one)");
    p->add_option("--runs", po.cfg.runs, "runs per Table II cell (paper: 25)")->capture_default_str();
    p->add_option("--fig6-runs", po.cfg.fig6_runs, "runs per Figure 6 point (default: --runs)");
    p->add_option("--seed", po.cfg.seed, "run i uses seed + i")->capture_default_str();
    p->add_option("--max-time", po.max_time,
                  "simulated seconds per run: SECONDS for every row and/or ROW=SECONDS or ROW=default (the task's "
                  "budget), comma-separated "
                  "(default: per task)");
    p->add_option("--threads", po.cfg.threads, "planning/evaluation threads of the parallel rows")
        ->capture_default_str();
    p->add_option("--calibrate", po.calibrate,
                  "how the DYNA rows' runs measure the K that stands for real time: lockstep-run (one lockstep "
                  "learning run per cell, kept in the cell's calibration.txt for its other runs) or random-model "
                  "(each run a few seconds on a random-action model: cheaper, but in the reduced sweep its runs "
                  "planned 0.57-0.91 CPU-s per second on the two-link and the cart-poles, docs/RESULTS.md)")
        ->capture_default_str();
    p->add_option("--rows", po.rows,
                  "rows, comma-separated (default all): sarsa, dyna, llfqi, dyna-single, sogp, dyna-mean, "
                  "dyna-current, dyna-random, dyna-known, fig6-lwr-K<k>, fig6-perfect-K<k>, or 'table2' / 'fig6'");
    p->add_option("--tasks", po.tasks, "tasks, comma-separated (default the four of Table II)");
    p->add_option("--twolink-reward", po.twolink_reward,
                  "two-link column's reward: grl (angles weighted 1, task twolink-grl, as the authors' code; "
                  "reproduces Table II's SARSA) or printed (Section V-A2's weight 5, task twolink)")
        ->capture_default_str();
    p->add_option("--fig6-k", po.fig6_k, "Figure 6's K values (each >= 1, once), comma-separated")->default_str("100,300,1000,3000,10000");
    p->add_flag("--all", po.all, "print finished runs too");
    p->add_flag("--progress", po.progress, "print one line: runs done / total and the time left");
    p->add_flag("--count", po.count, "print the number of runs the plan would print (not the finished or damaged)");
    p->add_option("--jobs", po.jobs, "parallel jobs (for --progress's time left)")->capture_default_str();
    p->callback([] { std::exit(finish("plan", plan_command())); });

    CLI::App* r = app.add_subcommand(
        "report",
        "merge a result folder into Table II (docs/RESULTS.md) and Figures 6-7. An unreadable result file is "
        "named and not counted as a run; exit 1 if a figure could not be made (the markdown file is then left "
        "as it was), 2 on a bad option");
    r->add_option("dir", ro.dir, "result folder (as given to `learn plan --dir`)")->required();
    r->add_option("--md", ro.md, "markdown file whose marked section is replaced")->capture_default_str();
    r->add_option("--figures", ro.figures, "folder for the PNGs")->capture_default_str();
    r->add_option("--note", ro.note, "a line shown in bold above the table (e.g. what was reduced)");
    r->add_option("--notes-file", ro.notes_file, "markdown appended to the generated section (discussion)");
    r->add_option("--command", ro.command, "the command that produced the results (shown)");
    r->add_option("--elapsed", ro.elapsed, "the sweep's elapsed wall time in seconds (shown)");
    r->add_option("--cores", ro.cores, "cores the sweep ran on (default: this machine's)");
    r->add_flag("--no-md", ro.no_md, "print the section only, do not touch the markdown file");
    r->callback([] { std::exit(finish("report", report_command())); });
}

}  // namespace rtdyna::fw::learn
