// toolchain/start_coverage.sh: bins a run's test returns by how far each test trial's start lies
// from the nearest earlier learning start (the `learn starts` column), within a time window; a
// test trial the starts file does not list and unreadable files are named errors.
#include "tests/firmware_host/program_runner.hpp"

#include <unistd.h>

#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <CppUTest/TestHarness.h>

using rtdyna::testing::run_command;

namespace {

const std::string script = std::string(RTDYNA_SOURCE_ROOT) + "/toolchain/start_coverage.sh";

// `learn starts` rows for two runs of a one-angle task: learning and test trials alternately,
// the test trials' distances to the nearest earlier learning start last.
const char* starts_csv =
    "run,trial,kind,s1,s2,nearest_learning_start\n"
    "1,1,learning,0.1,0,\n"
    "1,1,test,0.2,0,0.05\n"
    "1,2,learning,1.0,0,\n"
    "1,2,test,1.2,0,0.15\n"
    "1,3,learning,2.0,0,\n"
    "1,3,test,-2.0,0,0.6\n"
    "1,4,learning,3.0,0,\n"
    "1,4,test,2.8,0,0.12\n"
    "2,1,learning,0.5,0,\n"
    "2,1,test,0.7,0,0.25\n"
    "2,2,learning,0.3,0,\n"
    "2,2,test,1.5,0,0.9\n";

// `learn run --csv` rows: each run's test trials in order, a test every 3 s of learning.
const char* curves_csv =
    "task,algo,run,sim_time_s,test_return\n"
    "pendulum,dyna,1,3,-900\n"    // t = 3: before the window below
    "pendulum,dyna,1,6,-20\n"     // 0.15
    "pendulum,dyna,1,9,-100\n"    // 0.6
    "pendulum,dyna,1,12,-40\n"    // 0.12
    "pendulum,dyna,2,3,-60\n"     // 0.25, before the window
    "pendulum,dyna,2,6,-300\n";   // 0.9

struct Files {
    std::string dir, starts, curves;
    Files() {
        char tmpl[] = "/tmp/rtdyna-coverage-XXXXXX";
        dir = mkdtemp(tmpl) ? tmpl : "/tmp";
        starts = dir + "/starts.csv";
        curves = dir + "/curves.csv";
        std::ofstream(starts) << starts_csv;
        std::ofstream(curves) << curves_csv;
    }
    ~Files() {
        unlink(starts.c_str());
        unlink(curves.c_str());
        rmdir(dir.c_str());
    }
};

// The output line that begins with `label`, as the numbers after it.
std::vector<double> row(const std::string& out, const std::string& label) {
    std::istringstream in(out);
    for (std::string line; std::getline(in, line);) {
        if (line.rfind(label, 0) != 0) continue;
        std::istringstream rest(line.substr(label.size()));
        std::vector<double> v;
        for (double x; rest >> x;) v.push_back(x);
        return v;
    }
    return {};
}

}  // namespace

TEST_GROUP(StartCoverage){};

TEST(StartCoverage, bins_the_test_returns_in_the_window_by_their_starts_distance_to_experience) {
    Files f;
    const auto r = run_command("bash " + script + " " + f.curves + " " + f.starts + " 3 12");
    CHECK_EQUAL_TEXT(0, r.status, r.out.c_str());
    // Window (3, 12]: run 1's trials at 6, 9, 12 s and run 2's at 6 s.
    const std::vector<double> near = {2, -30, -40};  // 0.15 and 0.12: trials, mean, worst
    CHECK_TEXT(row(r.out, "[0.1, 0.2)") == near, r.out.c_str());
    const std::vector<double> far = {2, -200, -300};  // 0.6 and 0.9
    CHECK_TEXT(row(r.out, "[0.5, inf)") == far, r.out.c_str());
    const std::vector<double> all = {4, -115};
    CHECK_TEXT(row(r.out, "all") == all, r.out.c_str());
    // Bins without a trial in the window are not printed: 0.05 and 0.25 fall before it.
    CHECK_TEXT(r.out.find("[0, 0.1)") == std::string::npos, r.out.c_str());
    CHECK_TEXT(r.out.find("[0.2, 0.3)") == std::string::npos, r.out.c_str());
}

TEST(StartCoverage, takes_the_bin_edges_from_its_fifth_argument) {
    Files f;
    const auto r = run_command("bash " + script + " " + f.curves + " " + f.starts + " 0 100 '0.2 1'");
    CHECK_EQUAL_TEXT(0, r.status, r.out.c_str());
    const std::vector<double> low = {3, -320, -900};  // 0.05, 0.15, 0.12
    CHECK_TEXT(row(r.out, "[0, 0.2)") == low, r.out.c_str());
    const std::vector<double> mid = {3, -153.3, -300};  // 0.6, 0.25, 0.9
    CHECK_TEXT(row(r.out, "[0.2, 1)") == mid, r.out.c_str());
}

TEST(StartCoverage, a_test_trial_the_starts_file_does_not_list_is_a_named_error) {
    Files f;
    std::ofstream(f.curves, std::ios::app) << "pendulum,dyna,2,9,-10\n";  // run 2's third test
    const auto r = run_command("bash " + script + " " + f.curves + " " + f.starts + " 0 100");
    CHECK_EQUAL(2, r.status);
    CHECK_TEXT(r.out.find("start_coverage: run 2 trial 3 is not in the starts file") != std::string::npos, r.out.c_str());
    CHECK_TEXT(r.out.find("mean return") == std::string::npos, r.out.c_str());
}

TEST(StartCoverage, an_unreadable_file_or_too_few_arguments_is_a_named_error) {
    Files f;
    auto r = run_command("bash " + script + " " + f.dir + "/none.csv " + f.starts + " 0 100");
    CHECK_EQUAL(2, r.status);
    CHECK_TEXT(r.out.find("start_coverage: cannot read '" + f.dir + "/none.csv'") != std::string::npos, r.out.c_str());
    r = run_command("bash " + script + " " + f.curves);
    CHECK_EQUAL(2, r.status);
    CHECK_TEXT(r.out.find("start_coverage.sh CURVES.csv STARTS.csv TMIN TMAX [EDGES]") != std::string::npos, r.out.c_str());
}
