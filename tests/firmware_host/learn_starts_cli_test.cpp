// The learn program's `starts` subcommand: a run's trial start states as CSV, learning and test
// alternately, each test start with its distance to the nearest earlier learning start; runs
// numbered and seeded as learn run's; bad values are named errors.
#include "tests/firmware_host/program_runner.hpp"

#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include <CppUTest/TestHarness.h>

using rtdyna::testing::have_program;
using rtdyna::testing::run_program;

namespace {

std::vector<std::vector<std::string>> rows(const std::string& text) {
    std::vector<std::vector<std::string>> out;
    std::istringstream in(text);
    std::string line;
    while (std::getline(in, line)) {
        std::vector<std::string> f;
        std::size_t pos = 0;
        for (std::size_t c; (c = line.find(',', pos)) != std::string::npos; pos = c + 1) f.push_back(line.substr(pos, c - pos));
        f.push_back(line.substr(pos));
        out.push_back(f);
    }
    return out;
}

// The two-link's angles are s1 and s3 (periodic on [-pi, pi)), its start velocities zero.
double torus(double a1, double a2, double b1, double b2) {
    auto d = [](double x, double y) {
        const double t = std::fmod(std::fabs(x - y), 2 * M_PI);
        return std::fmin(t, 2 * M_PI - t);
    };
    return std::hypot(d(a1, b1), d(a2, b2));
}

}  // namespace

TEST_GROUP(LearnStartsCli){};

TEST(LearnStartsCli, lists_learning_and_test_starts_with_each_test_starts_nearest_earlier_learning_start) {
    if (!have_program("learn")) return;
    const auto r = run_program("learn", "starts --task twolink-grl --trials 5 --seed 1");
    CHECK_EQUAL_TEXT(0, r.status, r.out.c_str());
    const auto t = rows(r.out);
    LONGS_EQUAL(11, t.size());
    STRCMP_EQUAL("run,trial,kind,s1,s2,s3,s4,nearest_learning_start", r.out.substr(0, r.out.find('\n')).c_str());
    std::vector<std::pair<double, double>> learned;
    for (std::size_t i = 1; i < t.size(); ++i) {
        const auto& f = t[i];
        LONGS_EQUAL(8, f.size());
        STRCMP_EQUAL("1", f[0].c_str());
        LONGS_EQUAL((i + 1) / 2, std::stol(f[1]));
        const double a1 = std::stod(f[3]), a2 = std::stod(f[5]);
        DOUBLES_EQUAL(0.0, std::stod(f[4]), 0.0);
        DOUBLES_EQUAL(0.0, std::stod(f[6]), 0.0);
        if (i % 2 == 1) {
            STRCMP_EQUAL("learn", f[2].c_str());
            STRCMP_EQUAL("", f[7].c_str());
            learned.push_back({a1, a2});
        } else {
            STRCMP_EQUAL("test", f[2].c_str());
            double nearest = INFINITY;
            for (const auto& [b1, b2] : learned) nearest = std::fmin(nearest, torus(a1, a2, b1, b2));
            DOUBLES_EQUAL(nearest, std::stod(f[7]), 1e-12);
            CHECK(nearest > 0.0);
        }
    }
}

TEST(LearnStartsCli, a_batch_from_run_two_lists_run_two_of_a_batch_from_one) {
    if (!have_program("learn")) return;
    const auto both = run_program("learn", "starts --task twolink-grl --trials 4 --runs 2");
    const auto second = run_program("learn", "starts --task twolink-grl --trials 4 --first-run 2");
    CHECK_EQUAL(0, both.status);
    CHECK_EQUAL(0, second.status);
    const auto b = rows(both.out), s = rows(second.out);
    LONGS_EQUAL(17, b.size());
    LONGS_EQUAL(9, s.size());
    for (std::size_t i = 1; i < s.size(); ++i) {
        STRCMP_EQUAL("2", s[i][0].c_str());
        CHECK(b[i + 8] == s[i]);
    }
    CHECK(b[1][3] != s[1][3]);  // run 1 starts elsewhere, so the match is the seed's doing
}

TEST(LearnStartsCli, bad_values_are_named_errors) {
    if (!have_program("learn")) return;
    auto r = run_program("learn", "starts --task twolink-grl --trials 0");
    CHECK(r.status != 0);
    CHECK_TEXT(r.out.find("--trials must be in [1, 20000] (got 0)") != std::string::npos, r.out.c_str());
    r = run_program("learn", "starts --task nosuch");
    CHECK(r.status != 0);
    CHECK_TEXT(r.out.find("unknown task 'nosuch'") != std::string::npos, r.out.c_str());
    r = run_program("learn", "starts --task pendulum --first-run 0");
    CHECK(r.status != 0);
    CHECK_TEXT(r.out.find("--first-run must be >= 1") != std::string::npos, r.out.c_str());
}
