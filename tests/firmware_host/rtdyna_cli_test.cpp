// rtdyna's bad inputs that only the program itself shows: plan-bench's arguments, report's folder,
// a board whose state period the watchdog's stale window cannot cover, and a summary file that
// fails to be written at the end.
#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <string>

#include "tests/firmware_host/program_runner.hpp"

#include <CppUTest/TestHarness.h>

using rtdyna::testing::program_command;
using rtdyna::testing::run_command;
using rtdyna::testing::run_program;

namespace {

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

// A fresh empty folder under /tmp.
std::string temp_dir() {
    char name[] = "/tmp/rtdyna_cli_XXXXXX";
    return mkdtemp(name) ? name : "";
}

void remove_dir(const std::string& d) {
    const int rc = std::system(("rm -rf " + d).c_str());
    (void)rc;
}

}  // namespace

TEST_GROUP(RtdynaCli) {};

TEST(RtdynaCli, plan_bench_refuses_malformed_or_extra_arguments_by_name) {
    struct Case { const char* args; const char* named; };
    for (const Case& c : {Case{"x.bin 0.2abc", "SECONDS"}, Case{"x.bin 1 1abc", "PLANNERS"},
                          Case{"x.bin inf", "SECONDS"}, Case{"x.bin 0", "SECONDS"}, Case{"x.bin 1 0", "PLANNERS"},
                          Case{"x.bin 1 1 extra", "extra"}, Case{"", "CHECKPOINT"}}) {
        const auto r = run_program("rtdyna", std::string("plan-bench ") + c.args);
        LONGS_EQUAL_TEXT(2, r.status, c.args);
        CHECK_TEXT(contains(r.out, c.named) && contains(r.out, "plan-bench"), r.out.c_str());
    }
}

TEST(RtdynaCli, plan_bench_help_shows_the_usage) {
    const auto r = run_program("rtdyna", "plan-bench --help");
    LONGS_EQUAL(0, r.status);
    CHECK_TEXT(contains(r.out, "CHECKPOINT") && contains(r.out, "SECONDS") && contains(r.out, "PLANNERS"), r.out.c_str());
}

TEST(RtdynaCli, report_on_a_folder_without_a_log_is_a_bad_argument) {
    const std::string d = temp_dir();
    const auto r = run_program("rtdyna", "report " + d);
    remove_dir(d);
    LONGS_EQUAL(2, r.status);
    CHECK_TEXT(contains(r.out, d), r.out.c_str());
}

TEST(RtdynaCli, a_control_step_whose_stale_window_misses_the_state_period_is_refused_before_the_run) {
    const std::string d = temp_dir() + "/log";
    const auto r = run_command("timeout 20 " + program_command("rtdyna") + " --control-step-s 0.0011 --duration-s 1 --table-bits 12 --log-dir " + d);
    LONGS_EQUAL(2, r.status);
    CHECK_TEXT(contains(r.out, "--stale-cycles") && contains(r.out, "state period"), r.out.c_str());
    CHECK(access(d.c_str(), F_OK) != 0);  // nothing written
    remove_dir(d.substr(0, d.rfind('/')));
}

TEST(RtdynaCli, a_summary_json_that_fails_to_be_written_at_the_end_gives_a_non_zero_exit) {
    const std::string d = temp_dir();
    const auto r = run_program("rtdyna", "--duration-s 0.2 --table-bits 12 --best-effort --summary-json /dev/full --log-dir " + d);
    remove_dir(d);
    LONGS_EQUAL_TEXT(1, r.status, r.out.c_str());
    CHECK_TEXT(contains(r.out, "/dev/full"), r.out.c_str());
}

TEST(RtdynaCli, a_heartbeat_timeout_shorter_than_the_boards_heartbeat_period_is_refused_before_the_run) {
    const std::string d = temp_dir();
    const std::string cfg = d + "/w.toml";
    std::FILE* f = std::fopen(cfg.c_str(), "w");
    std::fputs("[watchdog]\nheartbeat_timeout_s = 0.05\n", f);
    std::fclose(f);
    const auto r = run_command("timeout 20 " + program_command("rtdyna") + " --config " + cfg +
                               " --duration-s 1 --table-bits 12 --log-dir " + d + "/log");
    LONGS_EQUAL(2, r.status);
    CHECK_TEXT(contains(r.out, "heartbeat_timeout_s") && contains(r.out, "100 ms"), r.out.c_str());
    CHECK(access((d + "/log").c_str(), F_OK) != 0);
    remove_dir(d);
}
