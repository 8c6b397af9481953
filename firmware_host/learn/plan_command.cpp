// `learn plan`: the Table II / Figure 6 / Figure 7 sweep as one shell command per line (one run of
// one (row, task, seed) each), for GNU parallel locally or across hosts, or a Slurm array.
// `learn report DIR`: merges the result files into Table II (docs/RESULTS.md, between markers)
// and the figures (docs/figures/*.png).
#include "firmware_host/learn/plan_command.hpp"

#include <CLI/CLI.hpp>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <optional>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "firmware_host/learn/choice.hpp"
#include "firmware_host/learn/commands.hpp"
#include "firmware_host/learn/report_core.hpp"

namespace rtdyna::fw::learn {
namespace {

struct PlanOpts {
    PlanConfig cfg;
    std::string rows, tasks, fig6_k;
    std::string twolink_reward = "grl";
    std::string max_time;
    std::string calibrate = "lockstep-run";
    bool all = false, progress = false, count = false;
    int jobs = 1;
} po;

struct ReportOpts {
    std::string dir;
    std::string md = "docs/RESULTS.md";
    std::string figures = "docs/figures";
    std::string note, command, notes_file;
    std::optional<double> elapsed;
    int cores = 0;
    bool no_md = false;
} ro;

CLI::App* g_app = nullptr;

std::vector<std::string> split(const std::string& s) {
    std::vector<std::string> out;
    std::string cur;
    std::istringstream in(s);
    while (std::getline(in, cur, ','))
        if (!cur.empty()) out.push_back(cur);
    return out;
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

int plan_command() {
    PlanConfig& c = po.cfg;
    if (c.runs < 1) return fail("plan", "--runs must be >= 1");
    if (c.threads < 1) return fail("plan", "--threads must be >= 1");
    if (po.jobs < 1) return fail("plan", "--jobs must be >= 1");
    using Cal = PlanConfig::Calibration;
    constexpr Choice<Cal> kCalibrations[] = {{"lockstep-run", Cal::lockstep_run}, {"random-model", Cal::random_model}};
    if (std::string e = choose("--calibrate", po.calibrate, kCalibrations, c.calibrate); !e.empty())
        return fail("plan", e + "; realtime-run needs the machine to itself, not a sweep's other jobs");
    for (const std::string& item : split(po.max_time)) {
        const std::size_t eq = item.find('=');
        const std::string v = eq == std::string::npos ? item : item.substr(eq + 1);
        if (eq != std::string::npos && v == "default") {  // this row: the task's own budget
            c.max_time_by_row[item.substr(0, eq)] = NAN;
            continue;
        }
        char* e = nullptr;
        const double x = std::strtod(v.c_str(), &e);
        if (v.empty() || *e != 0 || !(x > 0) || !std::isfinite(x))
            return fail("plan", "--max-time item '" + item + "' is not SECONDS or ROW=SECONDS with SECONDS > 0");
        if (eq == std::string::npos) c.max_time_s = x;
        else c.max_time_by_row[item.substr(0, eq)] = x;
    }
    c.rows = split(po.rows);
    c.tasks = split(po.tasks);
    if (po.twolink_reward == "grl") c.twolink_task = kTwolinkGrl;
    else if (po.twolink_reward == "printed") c.twolink_task = "twolink";
    else return fail("plan", "--twolink-reward must be grl or printed, not '" + po.twolink_reward + "'");
    for (const std::string& t : c.tasks)
        if (std::find(kTable2Tasks.begin(), kTable2Tasks.end(), t) == kTable2Tasks.end())
            return fail("plan", "unknown task '" + t + "' (Table II has pendulum, twolink, cartdoublepole, cartpole)");
    if (!po.fig6_k.empty()) {
        std::vector<long> k;
        std::string err;
        if (!parse_ints(po.fig6_k, k, err)) return fail("plan", "--fig6-k: " + err);
        for (long x : k)
            if (x < 0) return fail("plan", "--fig6-k values must be >= 0");
        c.fig6_k = k;
    }
    if (c.bin.empty()) c.bin = self_exe();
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
    int done = 0;
    for (const PlannedRun& r : runs) done += run_finished(r);
    if (po.count) {
        std::printf("%zu\n", runs.size() - static_cast<std::size_t>(po.all ? 0 : done));
        return 0;
    }
    if (po.progress) {
        // Time left: each unfinished run costs the mean wall time of its row's finished runs (or of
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
        for (const PlannedRun& r : runs) {
            if (run_finished(r)) continue;
            const auto it = row_wall.find(r.row + "/" + r.task);
            if (it != row_wall.end()) left += it->second.first / it->second.second;
            else left += std::max(r.wall_guess_s, all_n ? all_w / all_n : 0.0);
        }
        std::printf("[reproduce] %d/%zu runs done, %zu to go, time left %s\n", done, runs.size(),
                    runs.size() - static_cast<std::size_t>(done),
                    known ? ("~" + duration(left / po.jobs) + " at " + std::to_string(po.jobs) + " jobs").c_str()
                          : "unknown (no run finished yet)");
        return 0;
    }
    for (const PlannedRun& r : runs)
        if (po.all || !run_finished(r)) std::printf("%s\n", r.command.c_str());
    std::fprintf(stderr, "learn plan: %zu runs, %d already done, %zu printed\n", runs.size(), done,
                 po.all ? runs.size() : runs.size() - static_cast<std::size_t>(done));
    return 0;
}

int report_command() {
    std::vector<std::string> problems;
    const std::vector<RunFile> runs = load_results(ro.dir, &problems);
    if (runs.empty()) {
        for (const auto& p : problems) std::fprintf(stderr, "learn report: %s\n", p.c_str());
        return fail("report", "no finished runs in '" + ro.dir + "'");
    }
    ReportMeta meta;
    meta.title_note = ro.note;
    meta.command = ro.command;
    meta.elapsed_wall_s = ro.elapsed;
    meta.cores = ro.cores > 0 ? ro.cores : static_cast<int>(std::thread::hardware_concurrency());
    namespace fs = std::filesystem;
    std::error_code ec;
    meta.figures_rel = fs::relative(fs::absolute(ro.figures, ec), fs::absolute(fs::path(ro.md).parent_path(), ec), ec)
                           .string();
    if (meta.figures_rel.empty()) meta.figures_rel = ro.figures;
    const std::vector<std::string> pngs = write_figures(runs, ro.dir + "/report", ro.figures, &problems);
    meta.figures = pngs;
    std::string section = table2_markdown(runs, meta);
    if (!ro.notes_file.empty()) {
        std::ifstream in(ro.notes_file, std::ios::binary);
        if (!in) return fail("report", "cannot read --notes-file '" + ro.notes_file + "'");
        std::stringstream ss;
        ss << in.rdbuf();
        section += "\n" + ss.str();
    }
    std::printf("%s\n", section.c_str());
    for (const auto& p : pngs) std::printf("figure: %s/%s\n", ro.figures.c_str(), p.c_str());
    for (const auto& p : problems) std::fprintf(stderr, "learn report: %s\n", p.c_str());
    if (!ro.no_md) {
        std::string doc;
        {
            std::ifstream in(ro.md, std::ios::binary);
            std::stringstream ss;
            if (in) ss << in.rdbuf();
            doc = ss.str();
        }
        const std::string out = replace_marked(doc, section);
        const std::string tmp = ro.md + ".tmp";
        {
            std::ofstream o(tmp, std::ios::binary);
            o << out;
            if (!o) return fail("report", "cannot write '" + tmp + "'");
        }
        fs::rename(tmp, ro.md, ec);
        if (ec) return fail("report", "cannot replace '" + ro.md + "': " + ec.message());
        std::printf("wrote the Table II section of %s\n", ro.md.c_str());
    }
    return 0;
}

}  // namespace

void add_reproduction_commands(CLI::App& app) {
    g_app = &app;
    po.cfg.bin.clear();  // default: this binary (/proc/self/exe)
    CLI::App* p = app.add_subcommand(
        "plan", "print the Table II / Figure 6 / Figure 7 sweep, one `learn run` command per line (unfinished runs)");
    p->add_option("--dir", po.cfg.dir, "result folder")->capture_default_str();
    p->add_option("--bin", po.cfg.bin, "learn binary the lines call (default: this one)");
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
    p->add_option("--fig6-k", po.fig6_k, "Figure 6's K values, comma-separated")->default_str("100,300,1000,3000,10000");
    p->add_flag("--all", po.all, "print finished runs too");
    p->add_flag("--progress", po.progress, "print one line: runs done / total and the time left");
    p->add_flag("--count", po.count, "print the number of runs the plan would print");
    p->add_option("--jobs", po.jobs, "parallel jobs (for --progress's time left)")->capture_default_str();
    p->callback([] {
        const int rc = plan_command();
        std::fflush(stdout);
        std::exit(rc);
    });

    CLI::App* r = app.add_subcommand("report", "merge a result folder into Table II (docs/RESULTS.md) and Figures 6-7");
    r->add_option("dir", ro.dir, "result folder (as given to `learn plan --dir`)")->required();
    r->add_option("--md", ro.md, "markdown file whose marked section is replaced")->capture_default_str();
    r->add_option("--figures", ro.figures, "folder for the PNGs")->capture_default_str();
    r->add_option("--note", ro.note, "a line shown in bold above the table (e.g. what was reduced)");
    r->add_option("--notes-file", ro.notes_file, "markdown appended to the generated section (discussion)");
    r->add_option("--command", ro.command, "the command that produced the results (shown)");
    r->add_option("--elapsed", ro.elapsed, "the sweep's elapsed wall time in seconds (shown)");
    r->add_option("--cores", ro.cores, "cores the sweep ran on (default: this machine's)");
    r->add_flag("--no-md", ro.no_md, "print the section only, do not touch the markdown file");
    r->callback([] {
        const int rc = report_command();
        std::fflush(stdout);
        std::exit(rc);
    });
}

}  // namespace rtdyna::fw::learn
