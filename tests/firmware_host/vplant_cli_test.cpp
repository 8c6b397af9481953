// The vplant program itself: its loopback self-check, its flag errors, and a controller-side
// driver talking to a running vplant over a pty (Dynamixel for the two-link arm, SLCAN for the
// pendulum), reading the pty path from vplant's first output line.
#include "boards/board_factory.hpp"
#include "hal/bus_spec.hpp"
#include "tests/firmware_host/program_runner.hpp"

#include <chrono>
#include <cstdio>
#include <memory>
#include <string>
#include <thread>

#include <CppUTest/TestHarness.h>

using namespace rtdyna;
using namespace rtdyna::boards;

namespace {
bool have_vplant() { return rtdyna::testing::have_program("vplant"); }
std::string vplant_path() { return rtdyna::testing::program_path("vplant"); }
std::string vplant_command() { return rtdyna::testing::program_command("vplant"); }
using Run = rtdyna::testing::ProgramRun;
Run run_vplant(const std::string& args) { return rtdyna::testing::run_program("vplant", args); }
int64_t now_ns() {
    return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch()).count();
}
// Starts vplant, returns the pty slave path from its first line ("... --bus KIND:/dev/pts/N").
std::string start(const std::string& args, FILE*& p) {
    p = popen((vplant_command() + " " + args).c_str(), "r");
    if (!p) return "";
    char line[512];
    if (!fgets(line, sizeof line, p)) return "";
    const std::string s(line);
    const std::size_t bus = s.find("controller: --bus ");
    if (bus == std::string::npos) return "";
    const std::size_t at = s.find("/dev/pts/", bus);
    if (at == std::string::npos) return "";
    std::size_t end = at;
    while (end < s.size() && s[end] != ' ' && s[end] != '\n') ++end;
    return s.substr(at, end - at);
}
}  // namespace

TEST_GROUP(VplantCli) {
    void setup() override {
        if (!have_vplant()) UT_PRINT(("skipped: " + vplant_path() + " not built (make all)").c_str());
    }
};

TEST(VplantCli, loopback_self_check_reads_the_board_without_faults) {
    if (!have_vplant()) return;
    const Run r = run_vplant("--board cartpole --bus loopback --duration 0.7 --status-every 0.3");
    CHECK_EQUAL(0, r.status);
    CHECK_TEXT(r.out.find("driver rigproto") != std::string::npos, r.out.c_str());
    CHECK_TEXT(r.out.find("fresh=1 faults=none") != std::string::npos, r.out.c_str());
}

TEST(VplantCli, bad_flags_give_one_line_and_exit_2) {
    if (!have_vplant()) return;
    Run r = run_vplant("--board pendulum --bus loopback --drop 2");
    CHECK_EQUAL(2, r.status);
    CHECK(r.out.find("--drop") != std::string::npos);
    r = run_vplant("--board twolink --bus vcan0");
    CHECK_EQUAL(2, r.status);
    CHECK(r.out.find("serial") != std::string::npos);
    r = run_vplant("--board pendulum --bus loopback --initial 1,2,3");
    CHECK_EQUAL(2, r.status);
    CHECK(r.out.find("--initial needs 2") != std::string::npos);
    r = run_vplant("--board moon --bus loopback");
    CHECK_EQUAL(2, r.status);
}

TEST(VplantCli, dynamixel_driver_reads_a_running_vplant_arm_on_its_pty) {
    if (!have_vplant()) return;
    FILE* p = nullptr;
    const std::string pts = start("--board twolink --bus serial:pty --duration 1.2 --status-every 0 --initial 0.5,0,-0.5,0", p);
    CHECK_TEXT(!pts.empty(), "no pty path in vplant's first line");
    BoardConfig cfg;
    CHECK(default_board_config("twolink", Protocol::Dynamixel, cfg));
    cfg.serial_timeout_us = 20000;
    auto line = hal::open_stream("serial:" + pts);
    CHECK_TEXT(line.ok(), line.message().c_str());
    DriverResult d = make_driver(cfg, nullptr, line.get());
    CHECK(d.driver != nullptr);
    bool fresh = false;
    BoardState st;
    for (int i = 0; i < 20 && !fresh; ++i) {
        d.driver->poll(now_ns());
        fresh = d.driver->latest(st);
    }
    CHECK(fresh);
    DOUBLES_EQUAL(0.5, st.x[0], 0.02);
    DOUBLES_EQUAL(-0.5, st.x[2], 0.02);
    d.driver->enable();
    const double u[2] = {1.5, -1.0};
    for (int i = 0; i < 10; ++i) {
        d.driver->poll(now_ns());
        d.driver->command(u);
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    d.driver->poll(now_ns());
    CHECK(d.driver->latest(st));
    CHECK(st.x[1] > 0.05);  // driven at 25 % output
    CHECK(st.x[3] < -0.05);
    CHECK_FALSE(d.driver->faults().has(kFaultNotEnabled));
    d.driver->zero();
    pclose(p);
}

TEST(VplantCli, rig_driver_reads_a_running_vplant_pendulum_over_slcan) {
    if (!have_vplant()) return;
    FILE* p = nullptr;
    const std::string pts = start("--board pendulum --bus slcan:pty --duration 1.2 --status-every 0 --initial 1.0,0", p);
    CHECK_TEXT(!pts.empty(), "no pty path in vplant's first line");
    BoardConfig cfg;
    CHECK(default_board_config("pendulum", Protocol::Rig, cfg));
    auto bus = hal::open_can("slcan:" + pts);
    CHECK_TEXT(bus.ok(), bus.message().c_str());
    DriverResult d = make_driver(cfg, bus.get(), nullptr);
    CHECK(d.driver != nullptr);
    BoardState st;
    bool fresh = false;
    for (int i = 0; i < 50 && !fresh; ++i) {
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
        d.driver->poll(now_ns());
        fresh = d.driver->latest(st);
    }
    CHECK(fresh);
    // Released at 1 rad from upright it falls away from 0 on its own clock.
    CHECK(st.x[0] > 1.0);
    for (int i = 0; i < 20; ++i) {
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
        d.driver->poll(now_ns());
    }
    CHECK(d.driver->counters().frames_rx > 10);  // streamed every 5 ms
    CHECK_EQUAL(0u, d.driver->counters().decode_error_total());
    pclose(p);
}
