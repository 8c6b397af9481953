// The reproduction's plan and report logic (firmware_host/learn/report_core.*) on tiny synthetic
// result files. The learn program's sources are not a library, so the two it needs are compiled
// into this test directly.
#include "firmware_host/learn/report_core.cpp"
#include "firmware_host/learn/task_settings.cpp"
#include "tests/firmware_host/program_runner.hpp"
#include "tests/firmware_host/result_files.hpp"

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <CppUTest/TestHarness.h>

using namespace rtdyna::fw::learn;
using rtdyna::testing::make_tmp;
using rtdyna::testing::pendulum_curve;
using rtdyna::testing::write_run;
namespace fs = std::filesystem;

namespace {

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
    CHECK(run_state(runs[0]) == RunState::Absent);
    write_run(dir, "sarsa", "pendulum", static_cast<int>(runs[0].seed), pendulum_curve(100));
    CHECK(run_state(runs[0]) == RunState::Finished);
    CHECK(run_state(runs[1]) == RunState::Absent);
    // A killed run leaves only .part files: not finished.
    fs::create_directories(dir + "/sarsa/pendulum");
    std::ofstream(runs[1].stem + ".json.part") << "[";
    CHECK(run_state(runs[1]) == RunState::Absent);
    CHECK(runs[0].command.rfind("[ -e '" + runs[0].stem + ".json' ] ||", 0) == 0);
}

TEST(LearnPlan, a_damaged_result_is_neither_finished_nor_absent_and_names_the_file_at_fault) {
    std::vector<PlannedRun> runs = plan_runs(sarsa_plan(dir, 3, "pendulum"));
    write_run(dir, "sarsa", "pendulum", static_cast<int>(runs[0].seed), pendulum_curve(100));
    write_run(dir, "sarsa", "pendulum", static_cast<int>(runs[1].seed), pendulum_curve(100));
    std::ofstream(runs[1].stem + ".csv") << "task,algo,run,sim_time_s,test_return\npendulum,sarsa,1,3,-43";
    write_run(dir, "sarsa", "pendulum", static_cast<int>(runs[2].seed), pendulum_curve(100));
    std::ofstream(runs[2].stem + ".json") << "garbage";
    CHECK(run_state(runs[0]) == RunState::Finished);
    UnreadableResult why;
    CHECK(run_state(runs[1], &why) == RunState::Damaged);
    CHECK_EQUAL(runs[1].stem + ".csv", why.file);
    CHECK(run_state(runs[2], &why) == RunState::Damaged);
    CHECK_EQUAL(runs[2].stem + ".json", why.file);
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
    std::vector<UnreadableResult> problems;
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

TEST(LearnPlan, a_damaged_result_is_never_a_run_and_is_named_by_the_file_at_fault) {
    write_run(dir, "sarsa", "pendulum", 1, pendulum_curve(100));
    const std::string cell = dir + "/sarsa/pendulum/seed-";
    const std::string good_json = rtdyna::testing::file_text(cell + "1.json");
    auto damage_json = [&](int seed, const std::string& text) {
        write_run(dir, "sarsa", "pendulum", seed, pendulum_curve(100));
        std::ofstream(cell + std::to_string(seed) + ".json") << text;
    };
    damage_json(2, "garbage\n");
    damage_json(3, "");
    damage_json(4, good_json.substr(0, good_json.size() / 2));  // a copy cut short
    write_run(dir, "sarsa", "pendulum", 5, pendulum_curve(100));
    fs::remove(cell + "5.json");
    fs::create_directories(cell + "5.json");
    damage_json(6, good_json.substr(0, good_json.find("\"wall_s\"")) + "\"x\": 1}]\n");  // no wall_s
    write_run(dir, "sarsa", "cartpole", 7, {{1, -500}});  // a cart-pole run's file in the pendulum's folder
    fs::rename(dir + "/sarsa/cartpole/seed-7.json", cell + "7.json");
    fs::rename(dir + "/sarsa/cartpole/seed-7.csv", cell + "7.csv");
    auto damage_csv = [&](int seed, const std::string& text) {
        write_run(dir, "sarsa", "pendulum", seed, pendulum_curve(100));
        std::ofstream(cell + std::to_string(seed) + ".csv") << text;
    };
    damage_csv(8, "task,algo,run,sim_time_s,test_return\npendulum,sarsa,1,3,-4300\npendulum,sarsa,1,6,-36");  // cut
    damage_csv(9, "task,algo,run,sim_time_s,test_return\npendulum,sarsa,1,3,-4300\npendulum,sarsa,1,x,-3600\n");
    damage_csv(10, "task,algo,run,sim_time_s,test_return\npendulum,sarsa,1,6,-4300\npendulum,sarsa,1,3,-3600\n");
    damage_csv(11, "");
    write_run(dir, "sarsa", "pendulum", 12, pendulum_curve(100));
    fs::remove(cell + "12.csv");
    std::ofstream(cell + "1.bak.json") << good_json;  // a copy beside the result: not seed 1 twice

    std::vector<UnreadableResult> bad;
    const std::vector<RunFile> runs = load_results(dir, &bad);
    LONGS_EQUAL(1, runs.size());
    LONGS_EQUAL(1, runs[0].seed);
    const std::vector<std::string> expect = {cell + "1.bak.json", cell + "10.csv", cell + "11.csv", cell + "12.csv",
                                             cell + "2.json",     cell + "3.json",  cell + "4.json",  cell + "5.json",
                                             cell + "6.json",     cell + "7.json",  cell + "8.csv",   cell + "9.csv"};
    LONGS_EQUAL(expect.size(), bad.size());
    for (std::size_t i = 0; i < expect.size(); ++i) {
        CHECK_EQUAL(expect[i], bad[i].file);
        CHECK_FALSE(bad[i].why.empty());
    }
}

TEST(LearnPlan, a_markdown_file_with_a_lone_or_repeated_marker_is_refused_rather_than_losing_its_text) {
    const std::string b = kBeginMarker, e = kEndMarker;
    CHECK(marker_problem("# Results\n").empty());
    CHECK(marker_problem("a\n" + b + "\nold\n" + e + "\nb\n").empty());
    // A begin alone: the next report would replace all from it to the section it appended.
    CHECK_FALSE(marker_problem("a\n" + b + "\nold\nthe rest of the file\n").empty());
    CHECK_FALSE(marker_problem("a\n" + e + "\nold\n" + b + "\n").empty());
    CHECK_FALSE(marker_problem(b + "\n" + e + "\n" + b + "\n" + e + "\n").empty());
}

// ---- The `learn plan` command line ----
namespace {
using rtdyna::testing::ProgramRun;
ProgramRun plan(const std::string& args) { return rtdyna::testing::run_program("learn", "plan " + args); }
void check_refused(const std::string& args, const std::string& names) {
    const ProgramRun r = plan(args);
    const std::string what = args + ": " + r.out;
    LONGS_EQUAL_TEXT(2, r.status, what.c_str());
    CHECK_TEXT(r.out.find(names) != std::string::npos, what.c_str());
    CHECK_TEXT(r.out.find("mkdir") == std::string::npos, what.c_str());  // no line printed
}
}  // namespace

TEST_GROUP(LearnPlanCli){};

TEST(LearnPlanCli, an_empty_dir_or_bin_is_refused_and_no_line_writes_under_the_root) {
    check_refused("--dir ''", "--dir is empty");
    check_refused("--bin ''", "--bin is empty");
    check_refused("--dir \"$(printf '/tmp/a\\nb')\"", "--dir contains a newline");
    check_refused("--dir /etc/passwd", "--dir '/etc/passwd' is not a folder");
}

TEST(LearnPlanCli, figure6_K_below_1_or_given_twice_is_refused) {
    check_refused("--fig6-k 0", "--fig6-k values must be >= 1 (got 0)");
    check_refused("--fig6-k 100,-5", "--fig6-k values must be >= 1 (got -5)");
    check_refused("--fig6-k 100,300,100", "--fig6-k lists K 100 twice");
}

TEST(LearnPlanCli, fig6_runs_below_1_is_refused_not_taken_for_runs) {
    check_refused("--fig6-runs 0", "--fig6-runs must be >= 1 (got 0)");
    check_refused("--fig6-runs -3", "--fig6-runs must be >= 1 (got -3)");
    // Not given: --runs (2 rows x 2 tasks x 4 runs); given: its own count.
    ProgramRun r = plan("--rows fig6-lwr-K100,fig6-perfect-K100 --fig6-k 100 --runs 4 --count");
    CHECK_EQUAL("16\n", r.out);
    r = plan("--rows fig6-lwr-K100,fig6-perfect-K100 --fig6-k 100 --runs 4 --fig6-runs 1 --count");
    CHECK_EQUAL("4\n", r.out);
}

TEST(LearnPlanCli, an_empty_list_or_item_is_a_named_error_not_all_or_the_default) {
    for (const char* flag : {"--rows", "--tasks", "--max-time", "--fig6-k"}) {
        check_refused(std::string(flag) + " ''", flag);
        check_refused(std::string(flag) + " ,", flag);
    }
    check_refused("--rows sarsa,", "--rows needs comma-separated items, none empty (got 'sarsa,')");
    check_refused("--tasks ,pendulum", "--tasks needs comma-separated items");
    check_refused("--max-time 60,,sarsa=default", "--max-time needs comma-separated items");
}

TEST(LearnPlanCli, a_max_time_given_twice_for_the_same_rows_is_refused) {
    check_refused("--max-time 60,70", "--max-time gives SECONDS twice");
    check_refused("--max-time sarsa=60,dyna=10,sarsa=default", "--max-time gives row 'sarsa' twice");
}

TEST(LearnPlanCli, a_selection_of_no_cell_is_refused) {
    check_refused("--rows sogp --tasks twolink", "select no cell");
    check_refused("--rows fig6 --tasks cartpole", "select no cell");
}

TEST(LearnPlanCli, a_plan_that_cannot_be_written_out_exits_1) {
    // A group, so that only stdout goes to the full device (run_command adds 2>&1 after it).
    const ProgramRun r = rtdyna::testing::run_command("{ " + rtdyna::testing::program_command("learn") +
                                                      " plan --rows sarsa --runs 2 > /dev/full; }");
    LONGS_EQUAL_TEXT(1, r.status, r.out.c_str());
    CHECK_TEXT(r.out.find("learn plan: cannot write the output") != std::string::npos, r.out.c_str());
}

TEST(LearnPlanCli, progress_and_the_listing_name_a_damaged_result_and_do_not_count_it_as_done) {
    const std::string dir = make_tmp();
    write_run(dir, "sarsa", "pendulum", 1, pendulum_curve(100));
    write_run(dir, "sarsa", "pendulum", 2, pendulum_curve(100));
    std::ofstream(dir + "/sarsa/pendulum/seed-2.json") << "[\n  {\"task\": \"pendulum\"";  // cut short
    const std::string args = "--dir " + dir + " --rows sarsa --tasks pendulum --runs 3";
    ProgramRun r = plan(args + " --progress");
    LONGS_EQUAL_TEXT(0, r.status, r.out.c_str());
    CHECK_TEXT(r.out.find("1/3 runs done, 1 to go, 1 damaged") != std::string::npos, r.out.c_str());
    r = plan(args);
    LONGS_EQUAL_TEXT(0, r.status, r.out.c_str());
    CHECK_TEXT(r.out.find("damaged result " + dir + "/sarsa/pendulum/seed-2.json: truncated") != std::string::npos,
               r.out.c_str());
    CHECK_TEXT(r.out.find("seed-3.json") != std::string::npos, r.out.c_str());  // the run to go is printed
    CHECK_TEXT(r.out.find("--seed 2 ") == std::string::npos, r.out.c_str());    // the damaged one is not
    CHECK_TEXT(r.out.find("3 runs, 1 already done, 1 damaged, 1 printed") != std::string::npos, r.out.c_str());
    r = plan(args + " --count");
    CHECK_EQUAL("1\n", r.out);
    std::error_code ec;
    fs::remove_all(dir, ec);
}
