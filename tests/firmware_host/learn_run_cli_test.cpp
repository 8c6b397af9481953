// The learn program's `run` subcommand: --first-run gives a run the seed it has in a batch from 1,
// so a table's row can be split; a finished run's curve is in the CSV before the batch ends, in
// the batch's order; progress lines come within a run; bad values are named errors; a real-time
// calibration of K is made once and its runs are lockstep runs at that K, and a lockstep one's K
// is its planning rate per CPU-second; a calibration file hands one process's K to the next (two
// started together measure once), and refuses other options' Ks; a real-time run that plans in
// test trials paces them.
#include "tests/firmware_host/program_runner.hpp"

#include <stdlib.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <map>
#include <sstream>
#include <string>

#include <CppUTest/TestHarness.h>

using rtdyna::testing::file_text;
using rtdyna::testing::have_program;
using rtdyna::testing::run_program;

namespace {

// run number -> its CSV lines after the run column ("sim_time_s,test_return" per test trial)
std::map<int, std::string> curves_by_run(const std::string& csv) {
    std::map<int, std::string> out;
    std::ifstream in(csv);
    std::string line;
    std::getline(in, line);  // header
    while (std::getline(in, line)) {
        std::istringstream ls(line);
        std::string task, algo, run, rest;
        std::getline(ls, task, ',');
        std::getline(ls, algo, ',');
        std::getline(ls, run, ',');
        std::getline(ls, rest);
        out[std::stoi(run)] += rest + "\n";
    }
    return out;
}

// A short SARSA(lambda) batch (deterministic for a seed) with a small table.
std::string sarsa_batch(const std::string& csv, const std::string& extra) {
    return "run --task pendulum --algo sarsa --max-time 6 --seed 7 --table-bits 16 --quiet --csv " + csv + " " + extra;
}

// The number after "key": in a `learn run --json` file (its first summary); NaN if absent.
double json_field(const std::string& text, const std::string& key) {
    const auto at = text.find("\"" + key + "\": ");
    return at == std::string::npos ? NAN : std::stod(text.substr(at + key.size() + 4));
}

// `learn ARGS` fails and its output names the error.
void check_named_error(const std::string& args, const char* error) {
    const auto r = run_program("learn", args);
    CHECK(r.status != 0);
    CHECK_TEXT(r.out.find(error) != std::string::npos, r.out.c_str());
}

}  // namespace

// A short DYNA batch of two pendulum runs, for the calibrations.
const std::string kCalibratedBatch = "run --task pendulum --algo dyna --max-time 2 --seed 3 --table-bits 16 --runs 2 --quiet ";

TEST_GROUP(LearnRunCli) {
    std::string dir;
    void setup() override {
        if (!have_program("learn")) UT_PRINT("skipped: learn not built (make all)");
        char tmpl[] = "/tmp/learn_run_cli_test.XXXXXX";
        const char* d = mkdtemp(tmpl);
        dir = d ? d : "";
    }
    void teardown() override {
        if (!dir.empty()) system(("rm -rf " + dir).c_str());
    }
    // A calibrated batch's runs (its CSV, cal_csv) are the lockstep runs of kCalibratedBatch at k.
    void check_runs_are_the_lockstep_runs_at(long k, const std::string& cal_csv) {
        const auto again = run_program("learn", kCalibratedBatch + "--jobs 1 --lockstep " + std::to_string(k) + " --csv " + dir + "/k.csv");
        CHECK_EQUAL_TEXT(0, again.status, again.out.c_str());
        const std::string cal = file_text(cal_csv);
        CHECK(cal.find("pendulum,dyna,2,") != std::string::npos);
        STRCMP_EQUAL(cal.c_str(), file_text(dir + "/k.csv").c_str());
    }
};

TEST(LearnRunCli, a_batch_from_run_three_repeats_run_three_of_a_batch_from_one) {
    if (!have_program("learn")) return;
    CHECK_EQUAL(0, run_program("learn", sarsa_batch(dir + "/all.csv", "--runs 3")).status);
    const auto r = run_program("learn", sarsa_batch(dir + "/third.csv", "--runs 1 --first-run 3 --json " + dir + "/t.json"));
    CHECK_EQUAL_TEXT(0, r.status, r.out.c_str());
    const auto all = curves_by_run(dir + "/all.csv");
    const auto third = curves_by_run(dir + "/third.csv");
    LONGS_EQUAL(3, all.size());
    LONGS_EQUAL(1, third.size());
    CHECK(third.count(3) == 1);  // numbered as in the batch from 1
    CHECK(!third.at(3).empty());
    STRCMP_EQUAL(all.at(3).c_str(), third.at(3).c_str());
    CHECK(all.at(2) != all.at(3));  // the runs differ, so the match above is the seed's doing
    std::ifstream j(dir + "/t.json");
    const std::string json((std::istreambuf_iterator<char>(j)), std::istreambuf_iterator<char>());
    CHECK_TEXT(json.find("\"first_run\": 3") != std::string::npos, json.c_str());
}

TEST(LearnRunCli, a_first_run_below_one_is_a_named_error_and_runs_nothing) {
    if (!have_program("learn")) return;
    const auto r = run_program("learn", sarsa_batch(dir + "/none.csv", "--runs 1 --first-run 0"));
    CHECK(r.status != 0);
    CHECK_TEXT(r.out.find("--first-run must be >= 1") != std::string::npos, r.out.c_str());
    CHECK(access((dir + "/none.csv").c_str(), F_OK) != 0);  // validated before any file is written
}

TEST(LearnRunCli, a_bad_planning_start_is_a_named_error_that_lists_every_choice) {
    if (!have_program("learn")) return;
    const auto r = run_program("learn", "run --task pendulum --algo dyna --runs 1 --max-time 1 --start bogus");
    CHECK(r.status != 0);
    CHECK_TEXT(r.out.find("--start must be 'experienced', 'current', 'random' or 'task' (got 'bogus')") !=
                   std::string::npos,
               r.out.c_str());
}

TEST(LearnRunCli, a_bad_knn_search_is_a_named_error_in_run_and_in_bench_planning) {
    if (!have_program("learn")) return;
    const char* error = "--knn-search must be 'automatic', 'scan' or 'walk' (got 'tree')";
    check_named_error("run --task pendulum --algo dyna --runs 1 --max-time 1 --csv " + dir + "/none.csv --knn-search tree",
                      error);
    CHECK(access((dir + "/none.csv").c_str(), F_OK) != 0);
    check_named_error("bench-planning --task pendulum --model-size 100 --seconds 0.1 --knn-search tree", error);
}

TEST(LearnRunCli, a_planning_epsilon_outside_zero_to_one_is_a_named_error_and_runs_nothing) {
    if (!have_program("learn")) return;
    const std::string run = "run --task pendulum --algo dyna --runs 1 --max-time 1 --csv " + dir + "/none.csv ";
    check_named_error(run + "--plan-epsilon 1.5", "--plan-epsilon must be in [0, 1]");
    check_named_error(run + "--plan-epsilon -0.1", "--plan-epsilon must be in [0, 1]");
    CHECK(access((dir + "/none.csv").c_str(), F_OK) != 0);
}

TEST(LearnRunCli, what_test_trials_feed_the_model_is_checked_before_anything_runs) {
    if (!have_program("learn")) return;
    const std::string run = "run --task pendulum --algo dyna --runs 1 --max-time 1 --csv " + dir + "/none.csv ";
    check_named_error(run + "--model-from-tests some",
                      "--model-from-tests must be 'none', 'starts' or 'all' (got 'some')");
    check_named_error(run + "--model-from-tests starts --model-without-learning-transitions",
                      "--model-without-learning-transitions needs --model-from-tests all");
    CHECK(access((dir + "/none.csv").c_str(), F_OK) != 0);
}

TEST(LearnRunCli, a_finished_run_is_in_the_csv_while_the_next_run_is_still_going) {
    if (!have_program("learn")) return;
    // Each run takes about half a second of CPU, so run 2 is still going when run 1's line is read.
    const std::string csv = dir + "/two.csv";
    FILE* p = popen((rtdyna::testing::program_command("learn") + " run --task pendulum --algo sarsa "
                     "--max-time 6000 --seed 7 --table-bits 16 --runs 2 --jobs 1 --csv " + csv + " 2>&1")
                        .c_str(),
                    "r");
    CHECK(p != nullptr);
    std::string during;
    char line[512];
    while (fgets(line, sizeof line, p))
        if (std::string(line).find("run 1 (1/2 done)") != std::string::npos) {
            during = file_text(csv);
            break;
        }
    while (fgets(line, sizeof line, p)) {
    }
    CHECK_EQUAL(0, pclose(p));
    // By run 1's line the CSV held the header and run 1's whole curve: the end file's text up to
    // run 2. (Had the CSV been written only at the end, it would have been empty while run 2 ran.)
    const std::string at_end = file_text(csv);
    const std::size_t run2 = at_end.find("pendulum,sarsa,2,");
    CHECK(run2 != std::string::npos);
    CHECK(at_end.find("pendulum,sarsa,1,") < run2);
    CHECK_TEXT(during.compare(0, run2, at_end, 0, run2) == 0 && during.size() >= run2, during.c_str());
}

TEST(LearnRunCli, the_csv_is_the_same_whatever_the_number_of_jobs) {
    if (!have_program("learn")) return;
    CHECK_EQUAL(0, run_program("learn", sarsa_batch(dir + "/one.csv", "--runs 4 --jobs 1")).status);
    CHECK_EQUAL(0, run_program("learn", sarsa_batch(dir + "/four.csv", "--runs 4 --jobs 4")).status);
    const std::string one = file_text(dir + "/one.csv"), four = file_text(dir + "/four.csv");
    CHECK(one.find("pendulum,sarsa,4,") != std::string::npos);
    STRCMP_EQUAL(one.c_str(), four.c_str());
}

TEST(LearnRunCli, a_calibration_that_cannot_apply_is_a_named_error_before_anything_runs) {
    if (!have_program("learn")) return;
    const std::string run = "run --task pendulum --algo dyna --runs 1 --max-time 1 --csv " + dir + "/none.csv ";
    check_named_error(run + "--calibrate guess",
                      "--calibrate must be 'random-model', 'realtime-run' or 'lockstep-run' (got 'guess')");
    check_named_error(run + "--calibrate realtime-run --lockstep 100", "not with --lockstep K or --realtime");
    check_named_error(run + "--calibrate lockstep-run --realtime", "not with --lockstep K or --realtime");
    check_named_error(run + "--calibrate realtime-run --single-threaded", "--single-threaded has no real-time mode");
    CHECK(access((dir + "/none.csv").c_str(), F_OK) != 0);
}

TEST(LearnRunCli, a_realtime_run_calibration_runs_once_and_its_runs_are_the_lockstep_runs_at_the_k_it_printed) {
    if (!have_program("learn")) return;
    // Two seconds of real time on the pendulum, then two lockstep runs at the K it made.
    const auto r = run_program("learn", kCalibratedBatch + "--jobs 2 --calibrate realtime-run --csv " + dir + "/cal.csv");
    CHECK_EQUAL_TEXT(0, r.status, r.out.c_str());
    const auto first = r.out.find("realtime-equivalent: a real-time run");
    CHECK_TEXT(first != std::string::npos, r.out.c_str());
    CHECK_TEXT(r.out.find("realtime-equivalent", first + 1) == std::string::npos, r.out.c_str());  // once, for both jobs
    const auto at = r.out.find("-> K = ", first);
    CHECK_TEXT(at != std::string::npos, r.out.c_str());
    const long k = std::stol(r.out.substr(at + 7));
    CHECK(k > 0);
    check_runs_are_the_lockstep_runs_at(k, dir + "/cal.csv");
}

TEST(LearnRunCli, a_lockstep_run_calibration_sets_k_to_its_planning_rate_per_cpu_second_and_runs_at_that_k) {
    if (!have_program("learn")) return;
    const auto r = run_program("learn", kCalibratedBatch + "--jobs 2 --calibrate lockstep-run --csv " + dir +
                                            "/lcal.csv --json " + dir + "/lcal.json");
    CHECK_EQUAL_TEXT(0, r.status, r.out.c_str());
    // The random-model K first, then the lockstep run at it, once for both jobs.
    const auto k0_at = r.out.find("model) -> K = ");
    CHECK_TEXT(k0_at != std::string::npos, r.out.c_str());
    const long k0 = std::stol(r.out.substr(k0_at + 14));
    const auto first = r.out.find("realtime-equivalent: a lockstep run at K = " + std::to_string(k0) + " (");
    CHECK_TEXT(first != std::string::npos, r.out.c_str());
    CHECK_TEXT(r.out.find("realtime-equivalent: a lockstep run", first + 1) == std::string::npos, r.out.c_str());
    // K = K0 / (planning CPU-s per second planned), to the three places printed.
    const auto cpu_at = r.out.find("planned at ", first);
    const auto k_at = r.out.find("-> K = ", first);
    CHECK_TEXT(cpu_at != std::string::npos && k_at != std::string::npos, r.out.c_str());
    const double cpu = std::stod(r.out.substr(cpu_at + 11));
    const long k = std::stol(r.out.substr(k_at + 7));
    CHECK_TEXT(cpu > 0, r.out.c_str());
    DOUBLES_EQUAL(k0 / cpu, static_cast<double>(k), 0.0006 / cpu * (k0 / cpu) + 1);
    LONGS_EQUAL(k, std::lround(json_field(file_text(dir + "/lcal.json"), "k_chosen")));
    check_runs_are_the_lockstep_runs_at(k, dir + "/lcal.csv");
}

TEST(LearnRunCli, a_calibration_file_is_measured_by_the_first_process_and_reused_by_the_next_one) {
    if (!have_program("learn")) return;
    const std::string file = dir + "/calibration.txt";
    const std::string cell = "run --task pendulum --algo dyna --max-time 2 --table-bits 16 --runs 1 --quiet "
                             "--calibrate lockstep-run --calibration-file " + file;
    const auto first = run_program("learn", cell + " --seed 1 --json " + dir + "/1.json");
    CHECK_EQUAL_TEXT(0, first.status, first.out.c_str());
    CHECK_TEXT(first.out.find("realtime-equivalent: a lockstep run") != std::string::npos, first.out.c_str());
    const std::string measured = file_text(file);
    CHECK_TEXT(measured.find("\nk dyna-lockstep-run/pendulum ") != std::string::npos, measured.c_str());
    // Another seed is another run of the same cell: it measures nothing and plans at the same K.
    const auto second = run_program("learn", cell + " --seed 2 --json " + dir + "/2.json");
    CHECK_EQUAL_TEXT(0, second.status, second.out.c_str());
    CHECK_TEXT(second.out.find("realtime-equivalent:") == std::string::npos, second.out.c_str());
    CHECK_TEXT(second.out.find("measured earlier, from '" + file + "'") != std::string::npos, second.out.c_str());
    const double k = json_field(file_text(dir + "/1.json"), "k_chosen");
    CHECK(k >= 1);
    DOUBLES_EQUAL(k, json_field(file_text(dir + "/2.json"), "k_chosen"), 0);
    STRCMP_EQUAL(measured.c_str(), file_text(file).c_str());
}

TEST(LearnRunCli, two_processes_started_together_on_one_calibration_file_measure_once_and_plan_at_one_k) {
    if (!have_program("learn")) return;
    const std::string cell = rtdyna::testing::program_command("learn") +
                             " run --task pendulum --algo dyna --max-time 2 --table-bits 16 --runs 1 --quiet "
                             "--calibrate lockstep-run --calibration-file " + dir + "/calibration.txt";
    auto one = [&](int seed) {
        const std::string s = std::to_string(seed);
        return cell + " --seed " + s + " --json " + dir + "/" + s + ".json > " + dir + "/" + s + ".out 2>&1";
    };
    const auto r = rtdyna::testing::run_command("(" + one(1) + " & " + one(2) + "; wait)");
    CHECK_EQUAL_TEXT(0, r.status, r.out.c_str());
    const std::string out = file_text(dir + "/1.out") + file_text(dir + "/2.out");
    const auto first = out.find("realtime-equivalent: a lockstep run");
    CHECK_TEXT(first != std::string::npos, out.c_str());
    CHECK_TEXT(out.find("realtime-equivalent: a lockstep run", first + 1) == std::string::npos, out.c_str());
    CHECK_TEXT(out.find("measured earlier") != std::string::npos, out.c_str());
    const double k = json_field(file_text(dir + "/1.json"), "k_chosen");
    CHECK(k >= 1);
    DOUBLES_EQUAL(k, json_field(file_text(dir + "/2.json"), "k_chosen"), 0);
}

TEST(LearnRunCli, a_calibration_file_of_other_options_or_not_one_at_all_is_refused_and_left_as_it_was) {
    if (!have_program("learn")) return;
    const std::string file = dir + "/calibration.txt";
    const std::string run = "run --task pendulum --algo dyna --runs 1 --max-time 1 --csv " + dir + "/none.csv ";
    const std::string made = "config task=\"pendulum\" algo=\"dyna\" max-time=2\nk dyna/pendulum 1000\n";
    std::ofstream(file) << made;
    check_named_error(run + "--calibration-file " + file, "holds Ks measured for another configuration");
    // A config line with no options on it is a configuration too, not a wildcard.
    std::ofstream(file) << "config \nk dyna/pendulum 1000\n";
    check_named_error(run + "--calibration-file " + file, "holds Ks measured for another configuration");
    using namespace std::string_literals;
    for (const std::string& bad : {"k dyna/pendulum 0\n"s, "k dyna/pendulum 12x\n"s, "config a\nconfig b\n"s,
                                   "kay dyna/pendulum 5\n"s, "k dyna/pendulum 5\n"s, "config a\nk x 1\nk x 2\n"s,
                                   "config a\nk x 99999999999999999999\n"s, "config a\nk x 5\0junk\n"s}) {
        std::ofstream(file, std::ios::binary) << bad;
        const auto r = run_program("learn", run + "--calibration-file " + file);
        CHECK(r.status != 0);
        CHECK_TEXT(r.out.find("--calibration-file '" + file + "'") != std::string::npos, r.out.c_str());
        CHECK(bad == file_text(file));
    }
    check_named_error(run + "--calibration-file " + dir, "not a regular file");
    check_named_error(run + "--calibration-file " + dir + "/no/such/folder/c.txt", "cannot open");
    check_named_error(run + "--lockstep 100 --calibration-file " + file, "--algo dyna with these options measures none");
    check_named_error("run --task pendulum --algo sarsa --runs 1 --calibration-file " + file,
                      "--algo sarsa with these options measures none");
    CHECK(access((dir + "/none.csv").c_str(), F_OK) != 0);
}

TEST(LearnRunCli, a_realtime_run_that_plans_in_test_trials_gives_them_their_wall_clock_time_as_a_rig_would) {
    if (!have_program("learn")) return;
    // One learning trial and one test trial of the same length: paced, the pair takes at least
    // twice the learning time; a test trial run unpaced would take a few milliseconds.
    const auto r = run_program("learn", "run --task pendulum --algo dyna --realtime --plan-in-tests --max-time 1 "
                                        "--seed 3 --table-bits 16 --runs 1 --quiet --csv " + dir + "/rt.csv --json " +
                                            dir + "/rt.json");
    CHECK_EQUAL_TEXT(0, r.status, r.out.c_str());
    const std::string js = file_text(dir + "/rt.json");
    const double sim = json_field(js, "sim_time_mean_s"), wall = json_field(js, "wall_s");
    CHECK_TEXT(sim > 0, js.c_str());
    CHECK_TEXT(wall >= 2 * sim, js.c_str());
    // The K a lockstep run repeats is per control step planned in, learning and test alike: half
    // the planning per learning step when both trials are as long.
    const double per_learning = json_field(js, "k_per_step"), per_planned = json_field(js, "k_per_planned_step");
    CHECK_TEXT(per_planned > 0, js.c_str());
    DOUBLES_EQUAL(per_learning, 2 * per_planned, 1e-3 * per_learning);
}

TEST(LearnRunCli, progress_every_zero_gives_a_line_per_test_trial_and_quiet_gives_none) {
    if (!have_program("learn")) return;
    const std::string base = "run --task pendulum --algo sarsa --max-time 60 --seed 7 --table-bits 16 --runs 1 "
                             "--progress-every 0 --csv " + dir + "/p.csv";
    const auto r = run_program("learn", base);
    CHECK_EQUAL_TEXT(0, r.status, r.out.c_str());
    const auto curves = curves_by_run(dir + "/p.csv");
    const long trials = std::count(curves.at(1).begin(), curves.at(1).end(), '\n');
    CHECK(trials > 1);
    std::size_t lines = 0;
    for (std::size_t at = r.out.find("run 1: "); at != std::string::npos; at = r.out.find("run 1: ", at + 1)) ++lines;
    LONGS_EQUAL(trials, lines);
    CHECK_TEXT(r.out.find("of 60 s simulated, 1 trials, last test ") != std::string::npos, r.out.c_str());
    const auto q = run_program("learn", base + " --quiet");
    CHECK_EQUAL(0, q.status);
    CHECK_TEXT(q.out.find("run 1: ") == std::string::npos, q.out.c_str());
}

TEST(LearnRunCli, a_negative_progress_interval_is_a_named_error) {
    if (!have_program("learn")) return;
    const auto r = run_program("learn", sarsa_batch(dir + "/neg.csv", "--runs 1 --progress-every -1"));
    CHECK(r.status != 0);
    CHECK_TEXT(r.out.find("--progress-every must be a number of seconds >= 0") != std::string::npos, r.out.c_str());
    CHECK(access((dir + "/neg.csv").c_str(), F_OK) != 0);
}

TEST(LearnRunCli, bench_planning_reports_the_core_clock_that_turns_its_instruction_counts_into_cycles) {
    if (!have_program("learn")) return;
    const std::string json = dir + "/bp.json";
    const auto r = run_program("learn", "bench-planning --task pendulum --model-size 200 --seconds 0.05 --json " + json);
    CHECK_EQUAL_TEXT(0, r.status, r.out.c_str());
    CHECK_TEXT(r.out.find("core clock") != std::string::npos, r.out.c_str());
    const std::string text = file_text(json);
    const std::size_t at = text.find("\"core_ghz\": ");
    CHECK_TEXT(at != std::string::npos, text.c_str());
    const double ghz = std::strtod(text.c_str() + at + 12, nullptr);
    // A sanity range, not a speed: 0 or a runaway value would mean the add chain was not timed.
    CHECK_TEXT(ghz > 0.1 && ghz < 100, text.c_str());
}

TEST(LearnRunCli, bench_planning_times_the_tile_coding_both_ways_and_names_the_way_the_planners_use) {
    if (!have_program("learn")) return;
    const std::string json = dir + "/bp_tiles.json";
    const auto r = run_program("learn", "bench-planning --task twolink-grl --model-size 200 --seconds 0.05 --json " + json);
    CHECK_EQUAL_TEXT(0, r.status, r.out.c_str());
    CHECK_TEXT(r.out.find("tile coding of every action") != std::string::npos, r.out.c_str());
    const std::string text = file_text(json);
    const bool avx512 = text.find("\"tiles_isa\": \"avx512\"") != std::string::npos;
    CHECK_TEXT(avx512 || text.find("\"tiles_isa\": \"portable\"") != std::string::npos, text.c_str());
    for (const char* field : {"\"tiles_ns\": ", "\"tiles_portable_ns\": "}) {
        const std::size_t at = text.find(field);
        CHECK_TEXT(at != std::string::npos, text.c_str());
        CHECK_TEXT(std::strtod(text.c_str() + at + std::strlen(field), nullptr) > 0, text.c_str());
    }
}

TEST(LearnRunCli, a_run_refused_for_one_output_path_leaves_the_other_outputs_earlier_contents) {
    if (!have_program("learn")) return;
    const std::string csv = dir + "/old.csv", json = dir + "/old.json";
    std::ofstream(csv) << "earlier,curves\n";
    std::ofstream(json) << "[earlier]\n";
    auto r = run_program("learn", sarsa_batch(csv, "--runs 1 --json " + dir + "/missing/x.json"));
    CHECK_EQUAL_TEXT(2, r.status, r.out.c_str());
    CHECK_TEXT(r.out.find("--json: '" + dir + "/missing/x.json': its folder") != std::string::npos, r.out.c_str());
    STRCMP_EQUAL("earlier,curves\n", file_text(csv).c_str());  // was cut to its header before
    r = run_program("learn", sarsa_batch(dir, "--runs 1 --json " + json));  // --csv a folder
    CHECK_EQUAL_TEXT(2, r.status, r.out.c_str());
    CHECK_TEXT(r.out.find("--csv: '" + dir + "' is a folder") != std::string::npos, r.out.c_str());
    STRCMP_EQUAL("[earlier]\n", file_text(json).c_str());
}

TEST(LearnRunCli, one_file_for_csv_and_json_or_an_empty_file_name_is_a_named_error) {
    if (!have_program("learn")) return;
    check_named_error(sarsa_batch(dir + "/same", "--runs 1 --json " + dir + "/same"), "--csv and --json name the same file");
    check_named_error(sarsa_batch(dir + "/a.csv", "--runs 1 --json " + dir + "/../" +
                                                      dir.substr(dir.rfind('/') + 1) + "/a.csv"),
                      "the same file");
    check_named_error("run --task pendulum --runs 1 --max-time 1 --csv ''", "--csv: needs a file name");
    check_named_error("run --task pendulum --runs 1 --max-time 1 --json ''", "--json: needs a file name");
    CHECK(access((dir + "/same").c_str(), F_OK) != 0);
}

TEST(LearnRunCli, a_lockstep_k_outside_one_to_ten_to_the_eighth_is_a_named_error_for_dyna_and_llfqi) {
    if (!have_program("learn")) return;
    for (const char* algo : {"dyna", "llfqi"})
        for (const char* k : {"0", "-5", "100000001"}) {  // -5 was taken as "not given" and calibrated
            const auto r = run_program("learn", std::string("run --task pendulum --runs 1 --max-time 1 --algo ") + algo +
                                                    " --lockstep " + k + " --csv " + dir + "/k.csv");
            CHECK_EQUAL_TEXT(2, r.status, r.out.c_str());
            CHECK_TEXT(r.out.find("--lockstep") != std::string::npos, r.out.c_str());
        }
    CHECK(access((dir + "/k.csv").c_str(), F_OK) != 0);
}

TEST(LearnRunCli, a_calibration_on_fewer_than_100_transitions_or_longer_than_ten_minutes_is_refused) {
    if (!have_program("learn")) return;
    // A 0-transition model once calibrated to K = 2.3e6 and then ran for ever.
    check_named_error("run --task pendulum --algo dyna --runs 1 --max-time 1 --calibrate-size 0", "--calibrate-size");
    check_named_error("run --task pendulum --algo dyna --runs 1 --max-time 1 --calibrate-size 200 --model-capacity 150",
                      "--calibrate-size must not exceed --model-capacity");
    check_named_error("run --task pendulum --algo dyna --runs 1 --max-time 1 --calibrate-seconds 601",
                      "--calibrate-seconds must be in (0, 600]");
    check_named_error("run --task pendulum --algo llfqi --runs 1 --max-time 1 --llfqi-calibrate-size 99",
                      "--llfqi-calibrate-size");
}

TEST(LearnRunCli, planners_pinned_to_a_cpu_this_process_cannot_use_are_refused_before_any_run) {
    if (!have_program("learn")) return;
    const std::string json = dir + "/cpus.json";
    std::ofstream(json) << "[earlier]\n";
    const long cpus = sysconf(_SC_NPROCESSORS_CONF);
    for (const std::string& bad : {std::to_string(cpus), std::string("0,4096"), std::string("-1")}) {
        const auto r = run_program("learn", "run --task pendulum --algo dyna --lockstep 10 --runs 1 --max-time 1 --cpus " +
                                                bad + " --json " + json);
        CHECK_EQUAL_TEXT(2, r.status, r.out.c_str());
        CHECK_TEXT(r.out.find("--cpus") != std::string::npos, r.out.c_str());
    }
    STRCMP_EQUAL("[earlier]\n", file_text(json).c_str());  // a failed run once replaced it with "runs": 0
}

TEST(LearnRunCli, a_budget_past_ten_million_simulated_seconds_is_a_named_error_in_run_and_hashstats) {
    if (!have_program("learn")) return;
    check_named_error("run --task pendulum --runs 1 --max-time 1e300", "--max-time must be in (0, 10000000]");
    check_named_error("hashstats --task pendulum --max-time 1.1e7", "--max-time must be in (0, 1e+07]");
}

TEST(LearnRunCli, bench_planning_checks_its_output_and_its_counts_before_measuring) {
    if (!have_program("learn")) return;
    check_named_error("bench-planning --task pendulum --json " + dir, ("--json: '" + dir + "' is a folder").c_str());
    check_named_error("bench-planning --task pendulum --leaf-size 0", "--leaf-size: must be >= 1 (got 0)");
    check_named_error("bench-planning --task pendulum --steps -1", "--steps: must be >= 1");  // was ignored
    check_named_error("bench-planning --task pendulum --knn-eps -1", "--knn-eps must be >= 0");
}

TEST(LearnRunCli, more_runs_than_a_batch_can_hold_is_a_named_error_not_a_crash) {
    if (!have_program("learn")) return;
    // 2e9 runs ended in std::bad_alloc and an abort (exit 134).
    for (const char* cmd : {"run --task pendulum --max-time 1 --runs 2000000000", "starts --task pendulum --runs 100001",
                            "plan --rows sarsa --tasks pendulum --runs 100001"}) {
        const auto r = run_program("learn", cmd);
        CHECK_EQUAL_TEXT(2, r.status, (std::string(cmd) + ": " + r.out).c_str());
        CHECK_TEXT(r.out.find("--runs must be in [1, 100000]") != std::string::npos, r.out.c_str());
    }
}

TEST(LearnRunCli, an_option_of_another_algorithm_is_a_named_error_not_ignored) {
    if (!have_program("learn")) return;
    // --algo sarsa --lockstep 10 ran SARSA as if the option had not been given.
    check_named_error("run --task pendulum --runs 1 --max-time 1 --algo sarsa --lockstep 10",
                      "--lockstep is an option of --algo dyna, not of --algo sarsa");
    check_named_error("run --task pendulum --runs 1 --max-time 1 --algo dyna --lockstep 10 --llfqi-capacity 500",
                      "--llfqi-capacity is an option of --algo llfqi, not of --algo dyna");
    check_named_error("run --task pendulum --runs 1 --max-time 1 --algo llfqi --lockstep 10 --knn-eps 0",
                      "--knn-eps is an option of --algo dyna, not of --algo llfqi");
    // The timing options dyna registers are llfqi's too.
    const auto r = run_program("learn", "run --task pendulum --runs 1 --max-time 1 --quiet --algo llfqi --threads 1 --lockstep 10");
    CHECK_EQUAL_TEXT(0, r.status, r.out.c_str());
}

TEST(LearnRunCli, a_mistyped_subcommand_is_named_with_the_choices) {
    if (!have_program("learn")) return;
    // It read "A subcommand is required", naming neither the word nor the choices.
    const auto r = run_program("learn", "rnu --task pendulum");
    CHECK_EQUAL_TEXT(2, r.status, r.out.c_str());
    CHECK_TEXT(r.out.find("unknown subcommand 'rnu' (subcommands: run, ") != std::string::npos, r.out.c_str());
}
