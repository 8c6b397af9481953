// toolchain/bench_knn_search.sh (make bench-knn-search): each case's model walked, scanned and
// automatic, one table row of rates read back from learn bench-planning's JSON; a case learn
// rejects stops the script with learn's error.
#include "tests/firmware_host/program_runner.hpp"

#include <unistd.h>

#include <cstdlib>
#include <sstream>
#include <string>
#include <vector>

#include <CppUTest/TestHarness.h>

using rtdyna::testing::have_program;
using rtdyna::testing::program_path;
using rtdyna::testing::run_command;

namespace {

const std::string script = std::string(RTDYNA_SOURCE_ROOT) + "/toolchain/bench_knn_search.sh";

// The script's BUILD_DIR argument: the folder whose bin/ holds the learn the suites were built with.
std::string build_dir() {
    const std::string learn = program_path("learn");
    const std::string bin = learn.substr(0, learn.rfind('/'));
    return bin.substr(0, bin.rfind('/'));
}

// The table row of `task` and `size`, split on blanks and '|'.
std::vector<std::string> row(const std::string& out, const std::string& task, const std::string& size) {
    std::istringstream in(out);
    for (std::string line; std::getline(in, line);) {
        std::istringstream words(line);
        std::vector<std::string> w;
        for (std::string x; words >> x;)
            if (x != "|") w.push_back(x);
        if (w.size() >= 2 && w[0] == task && w[1] == size) return w;
    }
    return {};
}

}  // namespace

TEST_GROUP(BenchKnnSearch) {
    std::string dir;
    void setup() override {
        char tmpl[] = "/tmp/rtdyna-knn-search-XXXXXX";
        const char* d = mkdtemp(tmpl);
        dir = d ? d : "";
    }
    void teardown() override {
        if (!dir.empty()) CHECK_EQUAL(0, std::system(("rm -rf " + dir).c_str()));
    }
    std::string run(const std::string& cases) const {
        return "CASES='" + cases + "' ROUNDS=1 SECONDS_EACH=0.05 OUT_DIR=" + dir + "/json " + script + " " + build_dir();
    }
};

TEST(BenchKnnSearch, each_case_gets_a_row_of_both_rates_their_ratio_and_what_the_automatic_choice_took) {
    if (!have_program("learn")) return;
    const auto r = run_command(run("cartdoublepole:300 pendulum:1500"));
    CHECK_EQUAL_TEXT(0, r.status, r.out.c_str());
    // task, model, /tree, frac, walk/s, scan/s, ratio, faster, automatic, auto/s, /best
    const auto cdp = row(r.out, "cartdoublepole", "300");
    CHECK_EQUAL_TEXT(11u, cdp.size(), r.out.c_str());
    CHECK_EQUAL(100, std::atoi(cdp[2].c_str()));  // 3 actions, a tree each
    const double frac = std::atof(cdp[3].c_str());
    CHECK(frac > 0 && frac <= 1);
    const double walk = std::atof(cdp[4].c_str()), scan = std::atof(cdp[5].c_str());
    CHECK(walk > 0 && scan > 0);
    DOUBLES_EQUAL(scan / walk, std::atof(cdp[6].c_str()), 0.006);
    STRCMP_EQUAL(scan > walk ? "scan" : "walk", cdp[7].c_str());
    STRCMP_EQUAL("scan", cdp[8].c_str());  // 100 points a tree: the probe walks examine most of them
    CHECK(std::atof(cdp[9].c_str()) > 0);
    // The pendulum's 500 points a tree are walked (a probe fraction below the threshold).
    const auto pend = row(r.out, "pendulum", "1500");
    CHECK_EQUAL_TEXT(11u, pend.size(), r.out.c_str());
    STRCMP_EQUAL("walk", pend[8].c_str());
    CHECK(access((dir + "/json.txt").c_str(), R_OK) == 0);  // the table, beside the JSON folder
    CHECK(access((dir + "/json/cartdoublepole-300-scan-1.json").c_str(), R_OK) == 0);
}

TEST(BenchKnnSearch, a_case_learn_rejects_stops_the_script_with_learns_error) {
    if (!have_program("learn")) return;
    const auto r = run_command(run("nosuchtask:300"));
    CHECK(r.status != 0);
    CHECK_TEXT(r.out.find("unknown task 'nosuchtask'") != std::string::npos, r.out.c_str());
    CHECK(access((dir + "/json.txt").c_str(), F_OK) != 0);
}
