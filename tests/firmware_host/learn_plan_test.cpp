// The reproduction's plan and report logic (firmware_host/learn/report_core.*) on tiny synthetic
// result files. The learn program's sources are not a library, so the two it needs are compiled
// into this test directly.
#include "firmware_host/learn/report_core.cpp"
#include "firmware_host/learn/task_settings.cpp"

#include <stdlib.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <CppUTest/TestHarness.h>

using namespace rtdyna::fw::learn;
namespace fs = std::filesystem;

namespace {

std::string make_tmp() {
    char tmpl[] = "/tmp/learn_plan_test.XXXXXX";
    const char* d = mkdtemp(tmpl);
    return d ? d : "";
}

// A finished run as `learn run --runs 1 --json --csv` writes it.
void write_run(const std::string& dir, const std::string& row, const std::string& task, int seed,
               const std::vector<std::pair<double, double>>& curve, double wall_s = 1.5) {
    const std::string folder = dir + "/" + row + "/" + task;
    fs::create_directories(folder);
    std::ofstream c(folder + "/seed-" + std::to_string(seed) + ".csv");
    c << "task,algo,run,sim_time_s,test_return\n";
    for (const auto& [t, r] : curve) c << task << "," << row << ",1," << t << "," << r << "\n";
    std::ofstream j(folder + "/seed-" + std::to_string(seed) + ".json");
    j << "[\n  {\"task\": \"" << task << "\", \"algo\": \"dyna\", \"runs\": 1, \"rise_mean\": null, \"wall_s\": "
      << wall_s << ", \"max_time_s\": 60, \"k_chosen\": 1234}\n]\n";
}

// A pendulum curve (threshold -1000) that first holds >= -1000 for 3 trials from t = rise.
std::vector<std::pair<double, double>> pendulum_curve(double rise) {
    return {{rise / 4, -3000}, {rise / 2, -900}, {rise * 0.75, -2000}, {rise, -950},
            {rise * 1.5, -900}, {rise * 2, -850}, {rise * 3, -840}};
}

// A plan of the SARSA(λ) row on one column.
PlanConfig sarsa_plan(const std::string& dir, int runs, const std::string& column) {
    PlanConfig c;
    c.dir = dir;
    c.runs = runs;
    c.rows = {"sarsa"};
    c.tasks = {column};
    return c;
}

}  // namespace

TEST_GROUP(LearnPlan) {
    std::string dir;
    void setup() override { dir = make_tmp(); }
    void teardown() override {
        std::error_code ec;
        if (!dir.empty()) fs::remove_all(dir, ec);
    }
};

TEST(LearnPlan, prints_one_command_per_row_task_and_seed) {
    PlanConfig c;
    c.dir = dir;
    c.bin = "/x/learn";
    c.runs = 3;
    c.seed = 10;
    c.rows = {"sarsa", "dyna-known"};
    c.tasks = {"pendulum", "cartpole"};
    const std::vector<PlannedRun> runs = plan_runs(c);
    LONGS_EQUAL(2 * 2 * 3, runs.size());
    int seeds_11 = 0;
    for (const PlannedRun& r : runs) {
        CHECK(r.command.find("--runs 1 --seed " + std::to_string(r.seed)) != std::string::npos);
        CHECK(r.command.find("--task " + r.task) != std::string::npos);
        CHECK(r.command.find(r.stem + ".json.part") != std::string::npos);
        CHECK(r.command.find("\n") == std::string::npos);
        seeds_11 += r.seed == 11;
    }
    LONGS_EQUAL(4, seeds_11);
    CHECK(runs.back().command.find("--known-reward") != std::string::npos);
}

TEST(LearnPlan, follows_the_papers_blank_cells_and_per_row_time_caps) {
    PlanConfig c;
    c.dir = dir;
    c.runs = 1;
    c.rows = {"dyna-mean", "sarsa"};
    c.max_time_s = 60;
    c.max_time_by_row["sarsa"] = 3000;
    const std::vector<PlannedRun> runs = plan_runs(c);
    // Deterministic LWR: no cart-pole cell in Table II; SARSA on all four tasks.
    LONGS_EQUAL(3 + 4, runs.size());
    for (const PlannedRun& r : runs) {
        const std::string want = r.row == "sarsa" ? "--max-time 3000" : "--max-time 60";
        CHECK(r.command.find(want) != std::string::npos);
        CHECK_FALSE(r.row == "dyna-mean" && r.task == "cartpole");
    }
}

TEST(LearnPlan, skips_finished_runs_and_their_lines_guard_against_reruns) {
    std::vector<PlannedRun> runs = plan_runs(sarsa_plan(dir, 2, "pendulum"));
    LONGS_EQUAL(2, runs.size());
    CHECK_FALSE(run_finished(runs[0]));
    write_run(dir, "sarsa", "pendulum", static_cast<int>(runs[0].seed), pendulum_curve(100));
    CHECK(run_finished(runs[0]));
    CHECK_FALSE(run_finished(runs[1]));
    // A killed run leaves only .part files: not finished.
    fs::create_directories(dir + "/sarsa/pendulum");
    std::ofstream(runs[1].stem + ".json.part") << "[";
    CHECK_FALSE(run_finished(runs[1]));
    CHECK(runs[0].command.rfind("[ -e '" + runs[0].stem + ".json' ] ||", 0) == 0);
}

TEST(LearnPlan, dyna_cells_calibrate_once_in_their_own_file_and_every_cells_first_run_comes_first) {
    PlanConfig c;
    c.dir = dir;
    c.runs = 2;
    c.rows = {"sarsa", "dyna", "dyna-known", "llfqi", "fig6-lwr-K100"};
    c.fig6_k = {100};
    c.tasks = {"pendulum", "cartpole"};
    const std::vector<PlannedRun> runs = plan_runs(c);
    LONGS_EQUAL(2 * 2 * 4 + 2 * 1, runs.size());  // fig6 on the pendulum only here
    for (std::size_t i = 0; i < runs.size(); ++i) {
        const PlannedRun& r = runs[i];
        LONGS_EQUAL(i < runs.size() / 2 ? 1 : 2, r.seed);
        const bool dyna = r.row == "dyna" || r.row == "dyna-known";
        const std::string flag = "--calibrate lockstep-run --calibration-file '" + dir + "/" + r.row + "/" + r.task +
                                 "/calibration.txt'";
        CHECK_EQUAL_TEXT(dyna, r.command.find(flag) != std::string::npos, r.command.c_str());
        CHECK_EQUAL_TEXT(dyna, r.command.find("--calibrate") != std::string::npos, r.command.c_str());
    }
    c.calibrate = PlanConfig::Calibration::random_model;  // each run its own measurement: the lines of before
    for (const PlannedRun& r : plan_runs(c)) CHECK(r.command.find("--calibrat") == std::string::npos);
}

TEST(LearnPlan, figure6_rows_carry_their_K_and_model) {
    PlanConfig c;
    c.dir = dir;
    c.runs = 1;
    c.rows = {"fig6"};
    c.fig6_k = {100, 2000};
    const std::vector<SweepRow> rows = sweep_rows(c);
    LONGS_EQUAL(4, rows.size());
    for (const SweepRow& r : rows) {
        CHECK_FALSE(r.table2);
        CHECK(r.flags.find("--lockstep " + std::to_string(r.fig6_k)) != std::string::npos);
        CHECK_EQUAL(r.fig6_perfect, r.flags.find("--perfect-model") != std::string::npos);
        LONGS_EQUAL(2, r.tasks.size());
    }
}

TEST(LearnPlan, parses_curves_and_json_numbers_and_rejects_malformed_lines) {
    std::vector<rtdyna::learner::CurvePoint> c;
    CHECK(parse_curve_csv("task,algo,run,sim_time_s,test_return\npendulum,dyna,1,1.5,-900\npendulum,dyna,1,3,-800\n", c));
    LONGS_EQUAL(2, c.size());
    DOUBLES_EQUAL(3.0, c[1].sim_time_s, 0);
    DOUBLES_EQUAL(-800.0, c[1].test_return, 0);
    std::vector<rtdyna::learner::CurvePoint> bad;
    CHECK_FALSE(parse_curve_csv("task,algo,run,sim_time_s,test_return\npendulum,dyna,1,abc,-900\n", bad));
    const std::string js = "{\"rise_mean\": null, \"wall_s\": 2.5, \"k_chosen\": 1234}";
    CHECK_FALSE(json_number(js, "rise_mean").has_value());
    DOUBLES_EQUAL(2.5, *json_number(js, "wall_s"), 0);
    DOUBLES_EQUAL(1234, *json_number(js, "k_chosen"), 0);
    CHECK_FALSE(json_number(js, "absent").has_value());
    // JSON has no inf or nan; strtod reads them, the report must not (found by report_results_fuzz).
    const std::string damaged = "{\"wall_s\": nan, \"max_time_s\": 1e999, \"k_chosen\": -inf}";
    for (const char* key : {"wall_s", "max_time_s", "k_chosen"}) CHECK_FALSE(json_number(damaged, key).has_value());
}

TEST(LearnPlan, recomputes_rise_and_end_with_the_learners_statistics) {
    write_run(dir, "dyna", "pendulum", 1, pendulum_curve(10));
    write_run(dir, "dyna", "pendulum", 2, pendulum_curve(20));
    write_run(dir, "dyna", "pendulum", 3, {{1, -3000}, {2, -2500}});  // never passes -1000
    // A malformed result is skipped and named.
    fs::create_directories(dir + "/dyna/cartpole");
    std::ofstream(dir + "/dyna/cartpole/seed-1.json") << "{}";
    std::vector<std::string> problems;
    const std::vector<RunFile> runs = load_results(dir, &problems);
    LONGS_EQUAL(3, runs.size());
    LONGS_EQUAL(1, problems.size());
    const CellStats s = cell_stats(runs, "dyna", "pendulum");
    LONGS_EQUAL(3, s.runs);
    LONGS_EQUAL(2, s.reached);
    const auto expect = rtdyna::learner::mean_ci95({10.0, 20.0});
    DOUBLES_EQUAL(15.0, s.rise.mean, 1e-9);
    DOUBLES_EQUAL(expect.ci95, s.rise.ci95, 1e-9);
    LONGS_EQUAL(3, s.end.n);
    DOUBLES_EQUAL(1234, *s.k_mean, 0);
    DOUBLES_EQUAL(4.5, s.wall_s, 1e-9);
}

TEST(LearnPlan, marks_exactly_the_cells_whose_intervals_do_not_overlap) {
    CHECK(ci_overlap(10, 1, 12, 1));
    CHECK_FALSE(ci_overlap(10, 0.9, 12, 1));
    CHECK(ci_overlap(14.9, 2.0, 14.9, 0));
    // DYNA pendulum: rise 15 (paper 14.9 (2.0)) overlaps; end about -840 vs paper -832 (6.6).
    write_run(dir, "dyna", "pendulum", 1, pendulum_curve(14));
    write_run(dir, "dyna", "pendulum", 2, pendulum_curve(16));
    const std::vector<RunFile> runs = load_results(dir);
    const std::string md = table2_markdown(runs, ReportMeta{});
    const std::size_t row = md.find("| Parallel DYNA");
    CHECK(row != std::string::npos);
    const std::string line = md.substr(row, md.find('\n', row) - row);
    // Cells of that row: rise (overlaps: no mark), end (identical runs, CI 0 at mean of the last
    // 7 trials, far from -832 ± 6.6: marked), the other tasks empty.
    const std::size_t c1 = line.find('|', 1), c2 = line.find('|', c1 + 1), c3 = line.find('|', c2 + 1);
    const std::string rise = line.substr(c1, c2 - c1), end = line.substr(c2, c3 - c2);
    CHECK(rise.find("14.9") != std::string::npos);
    CHECK(rise.find("✗") == std::string::npos);
    CHECK(end.find("✗") != std::string::npos);
    CHECK(md.find("PILCO") != std::string::npos);
}

TEST(LearnPlan, replaces_only_the_marked_section) {
    const std::string doc = "# Results\n\nintro  text\n";
    const std::string once = replace_marked(doc, "table v1");
    CHECK(once.rfind(doc, 0) == 0);
    CHECK(once.find(std::string(kBeginMarker) + "\ntable v1\n" + kEndMarker) != std::string::npos);
    const std::string edited = once + "\n## later section\nkept\n";
    const std::string twice = replace_marked(edited, "table v2");
    CHECK(twice.find("table v1") == std::string::npos);
    CHECK(twice.find("table v2") != std::string::npos);
    CHECK(twice.rfind(doc, 0) == 0);
    CHECK(twice.find("\n## later section\nkept\n") != std::string::npos);
    CHECK_EQUAL(twice, replace_marked(twice, "table v2"));
}

TEST(LearnPlan, learning_curve_band_is_over_runs_on_a_log_grid) {
    RunFile a, b;
    a.curve = {{1, -10}, {10, -5}, {100, 0}};
    b.curve = {{2, -20}, {10, -15}, {50, -10}};
    const std::vector<BandPoint> band = curve_band({&a, &b}, 5);
    LONGS_EQUAL(5, band.size());
    DOUBLES_EQUAL(2.0, band.front().t, 1e-12);   // the latest first point
    DOUBLES_EQUAL(50.0, band.back().t, 1e-9);    // the earliest last point
    DOUBLES_EQUAL(-15.0, band.front().mean, 1e-12);  // (-10 + -20) / 2
    DOUBLES_EQUAL(-7.5, band.back().mean, 1e-12);    // (-5 + -10) / 2
    for (const BandPoint& p : band) CHECK(p.lo <= p.mean && p.mean <= p.hi);
    CHECK(band[1].t > band[0].t);
}

TEST(LearnPlan, two_link_column_runs_the_grl_reward_unless_the_printed_one_is_asked) {
    PlanConfig c = sarsa_plan(dir, 1, "twolink");
    std::vector<PlannedRun> runs = plan_runs(c);
    LONGS_EQUAL(1, runs.size());
    CHECK_EQUAL("twolink-grl", runs[0].task);
    CHECK(runs[0].command.find("--task twolink-grl ") != std::string::npos);
    CHECK(runs[0].stem.find("/sarsa/twolink-grl/") != std::string::npos);
    c.twolink_task = "twolink";
    runs = plan_runs(c);
    CHECK_EQUAL("twolink", runs[0].task);
    CHECK(runs[0].command.find("--task twolink ") != std::string::npos);
}

TEST(LearnPlan, report_fills_the_two_link_column_from_twolink_grl_runs_against_the_papers_cell) {
    // twolink-grl's threshold is -100: these curves pass it at t = 500 and 700.
    for (int seed : {1, 2}) {
        const double rise = seed == 1 ? 500 : 700;
        write_run(dir, "sarsa", "twolink-grl", seed,
                  {{rise / 2, -400}, {rise, -90}, {rise * 1.5, -80}, {rise * 2, -78}, {rise * 3, -77}});
    }
    const std::vector<RunFile> runs = load_results(dir);
    CHECK_EQUAL("twolink-grl", column_task(runs, "twolink"));
    CHECK_EQUAL("cartpole", column_task(runs, "cartpole"));
    LONGS_EQUAL(1, task_index("twolink-grl"));
    const std::string md = table2_markdown(runs, ReportMeta{});
    CHECK(md.find("two-link manipulator (`twolink-grl`) rise (s)") != std::string::npos);
    const std::size_t row = md.find("| SARSA(λ)");
    const std::string line = md.substr(row, md.find('\n', row) - row);
    CHECK(line.find("**600 (") != std::string::npos);  // mean of 500 and 700
    CHECK(line.find("4242 (439)") != std::string::npos);  // the paper's two-link cell beside it
}
