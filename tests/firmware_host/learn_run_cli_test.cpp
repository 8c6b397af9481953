// The learn program's `run` subcommand: --first-run gives a run the seed it has in a batch from 1,
// so a table's row can be split, and bad values are named errors.
#include "tests/firmware_host/program_runner.hpp"

#include <stdlib.h>
#include <unistd.h>

#include <fstream>
#include <iterator>
#include <map>
#include <sstream>
#include <string>

#include <CppUTest/TestHarness.h>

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

}  // namespace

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
