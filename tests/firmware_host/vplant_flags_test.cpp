// vplant's bad inputs on the command line and in its board file: one line naming the flag or key
// and the value, exit 2, before the board runs. And rtdyna refusing the same board file.
#include "tests/firmware_host/program_runner.hpp"

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>

#include <CppUTest/TestHarness.h>

namespace {
using Run = rtdyna::testing::ProgramRun;
bool have(const char* name) { return rtdyna::testing::have_program(name); }
Run vplant(const std::string& args) { return rtdyna::testing::run_program("vplant", args); }
bool has(const Run& r, const std::string& s) { return r.out.find(s) != std::string::npos; }
std::string write_tmp(const std::string& text) {
    char name[] = "/tmp/vplant_flags_XXXXXX";
    const int fd = mkstemp(name);
    if (fd >= 0) close(fd);
    std::ofstream(name) << text;
    return name;
}
// The one-line usage error: exit 2, the board never started (no status line: "late=").
void check_usage_error(const Run& r, const std::string& args) {
    CHECK_EQUAL_TEXT(2, r.status, (args + " -> " + r.out).c_str());
    CHECK_TEXT(r.out.find("late") == std::string::npos, (args + " -> " + r.out).c_str());
    CHECK_TEXT(r.out.find('\n') == r.out.size() - 1, (args + " -> " + r.out).c_str());
}
}  // namespace

TEST_GROUP(VplantFlags) {
    void setup() override {
        if (!have("vplant")) UT_PRINT("skipped: vplant not built (make all)");
    }
};

TEST(VplantFlags, a_delay_beyond_255_ticks_is_refused_on_the_flags_by_the_rule_of_the_file) {
    if (!have("vplant")) return;
    const std::string a = "--board pendulum --bus loopback --duration 0.2 --delay-ms 100 --tick-us 50";
    Run r = vplant(a);
    check_usage_error(r, a);
    CHECK_TEXT(has(r, "--delay-ms") && has(r, "2000 ticks") && has(r, "255"), r.out.c_str());
    // 200 ticks of the file's 1 ms tick are fine; a faster tick on the flags makes them 400.
    const std::string path = write_tmp("[virtual]\ntick_us = 1000\ndelay_ms = 200\n");
    const std::string b = "--board pendulum --bus loopback --duration 0.2 --config " + path + " --tick-us 500";
    r = vplant(b);
    check_usage_error(r, b);
    CHECK_TEXT(has(r, "400 ticks"), r.out.c_str());
    std::remove(path.c_str());
}

TEST(VplantFlags, every_malformed_or_unknown_bus_is_a_usage_error_naming_the_flag_and_value) {
    if (!have("vplant")) return;
    for (const char* bus : {"''", "socketcan:", "slcan:", "nope", "serial:", "foo:bar"}) {
        const std::string a = std::string("--board pendulum --duration 0.2 --bus ") + bus;
        const Run r = vplant(a);
        check_usage_error(r, a);
        CHECK_TEXT(has(r, "--bus") && has(r, "expected"), r.out.c_str());
        CHECK_TEXT(!has(r, "adapter"), r.out.c_str());  // vplant's own role, not what the user wrote
    }
    const Run r = vplant("--board pendulum --duration 0.2 --bus nope");
    CHECK_TEXT(has(r, "'nope'"), r.out.c_str());
}

TEST(VplantFlags, a_bound_below_alone_is_named_without_the_largest_double) {
    if (!have("vplant")) return;
    for (const char* flag : {"--stall-at -1", "--pos-noise -0.5", "--duration -2", "--bus-off-at 1 --bus-off-ms 0"}) {
        const std::string a = std::string("--board pendulum --bus loopback ") + flag;
        const Run r = vplant(a);
        check_usage_error(r, a);
        CHECK_TEXT(has(r, ">= 0") || has(r, "> 0"), r.out.c_str());
        CHECK_TEXT(r.out.size() < 120, r.out.c_str());
    }
}

TEST(VplantFlags, fault_and_wiring_flags_that_would_do_nothing_are_refused) {
    if (!have("vplant")) return;
    const struct {
        const char* args;
        const char* named;
    } cases[] = {
        {"--board pendulum --bus loopback --stall-for 1", "--stall-at"},
        {"--board pendulum --bus loopback --bus-off-ms 50", "--bus-off-at"},
        {"--board twolink --bus serial:pty --bus-off-at 0.1", "--bus-off-at"},
        {"--board pendulum --bus loopback --protocol odrive --node 5", "--node"},
        {"--board pendulum --bus loopback --bus-off-at 0.1 --bus-off-ms 1e300", "--bus-off-ms"},  // int64 ns overflow
    };
    for (const auto& c : cases) {
        const Run r = vplant(c.args);
        check_usage_error(r, c.args);
        CHECK_TEXT(has(r, c.named), r.out.c_str());
    }
}

TEST(VplantFlags, the_start_state_of_the_file_is_used_even_when_its_first_number_is_zero) {
    if (!have("vplant")) return;
    // Upright with 2 rad/s: after 0.2 s it is still near 0; a draw from the start distribution
    // hangs down at -pi.
    const std::string path = write_tmp("[virtual]\ninitial = [0.0, 2.0]\n");
    const Run r = vplant("--board pendulum --bus loopback --duration 0.2 --status-every 0 --config " + path);
    CHECK_EQUAL_TEXT(0, r.status, r.out.c_str());
    const std::size_t x = r.out.rfind("x=[");
    CHECK_TEXT(x != std::string::npos, r.out.c_str());
    CHECK_TEXT(std::fabs(std::atof(r.out.c_str() + x + 3)) < 1.5, r.out.c_str());
    std::remove(path.c_str());
}

TEST(VplantFlags, a_protocol_on_the_flags_that_the_file_contradicts_is_refused) {
    if (!have("vplant")) return;
    const std::string path = write_tmp("protocol = \"rig\"\n");
    const std::string a = "--board pendulum --bus loopback --protocol odrive --config " + path;
    const Run r = vplant(a);
    check_usage_error(r, a);
    CHECK_TEXT(has(r, "--protocol odrive") && has(r, path), r.out.c_str());
    std::remove(path.c_str());
}

TEST(VplantFlags, rtdyna_refuses_a_board_file_whose_virtual_table_vplant_refuses) {
    if (!have("rtdyna")) return;
    for (const char* table : {"tick_us = 10", "delay_ms = 1000", "seed = -1"}) {
        const std::string path = write_tmp(std::string("[virtual]\n") + table + "\n");
        char dir[] = "/tmp/vplant_flags_log_XXXXXX";
        CHECK(mkdtemp(dir) != nullptr);
        const std::string log = std::string(dir) + "/log";
        const Run r = rtdyna::testing::run_program(
            "rtdyna", "--board pendulum --bus loopback --duration-s 0.3 --board-config " + path + " --log-dir " + log);
        CHECK_EQUAL_TEXT(2, r.status, r.out.c_str());
        const std::string key = std::string("virtual.") + std::string(table).substr(0, std::string(table).find(' '));
        CHECK_TEXT(has(r, path) && has(r, key), r.out.c_str());
        CHECK_TEXT(access(log.c_str(), F_OK) != 0, "a refused board file left a log folder");
        rmdir(dir);
        std::remove(path.c_str());
    }
}
