// The Dynamixel driver against the RX-28 emulator of a virtual two-link arm over a pty (the
// emulator on the master side, the driver on the slave opened as a serial port), with the board
// running as a real-time thread, and the bus time per control step.
#include "boards/dynamixel/driver.hpp"
#include "boards/dynamixel/emulator.hpp"
#include "boards/dynamixel/rx28.hpp"
#include "boards/virtual/virtual_board.hpp"
#include "boards/twolink/physics.hpp"
#include "hal/pty.hpp"
#include "hal/serial_port.hpp"
#include "rt/alloc_guard.hpp"

#include <chrono>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <thread>

#include <CppUTest/TestHarness.h>

using namespace rtdyna;
using namespace rtdyna::boards;

namespace {
int64_t now_ns() {
    return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch()).count();
}
struct Arm {
    std::unique_ptr<hal::Pty> pty;
    std::unique_ptr<hal::SerialPort> port;
    BoardConfig cfg;
    std::unique_ptr<VirtualBoard> board;
    std::unique_ptr<dynamixel::Driver> drv;
    explicit Arm(const Plant& plant, VirtualConfig vc = {}) {
        CHECK(default_board_config("twolink", Protocol::Dynamixel, cfg));
        cfg.serial_timeout_us = 20000;  // generous: the VM's scheduler, not the protocol
        auto p = hal::Pty::open();
        CHECK_TEXT(p.ok(), p.message().c_str());
        pty = p.release();
        hal::SerialConfig sc;
        sc.baud = 1000000;
        auto s = hal::SerialPort::open(pty->slave_path(), sc);
        CHECK_TEXT(s.ok(), s.message().c_str());
        port = s.release();
        board = std::make_unique<VirtualBoard>(plant, cfg, vc);
        CHECK_EQUAL(std::string(""), board->attach_stream(*pty));
        drv = std::make_unique<dynamixel::Driver>(*port, cfg);
        board->start();
    }
    ~Arm() { board->stop(); }
};
}  // namespace

TEST_GROUP(DynamixelDriver) {};

TEST(DynamixelDriver, reads_both_joints_in_rx28_units_and_drives_them_in_wheel_mode) {
    twolink::Plant plant;
    VirtualConfig vc;
    vc.initial[0] = -0.785;  // the paper's "pick" position [-pi/4, 0, pi/4, 0]
    vc.initial[2] = 0.785;
    Arm arm(plant, vc);
    arm.drv->poll(now_ns());
    BoardState st;
    CHECK(arm.drv->latest(st));
    DOUBLES_EQUAL(-0.785, st.x[0], rx28::kRadPerPosUnit);
    DOUBLES_EQUAL(0.785, st.x[2], rx28::kRadPerPosUnit);
    CHECK(arm.drv->faults().has(kFaultNotEnabled));

    arm.drv->enable();
    CHECK_EQUAL(0, arm.board->snapshot().faults.dropped);
    const double u[2] = {1.5, -1.0};  // the task's largest torques = 25 % output
    for (int i = 0; i < 6; ++i) {
        arm.drv->poll(now_ns());
        arm.drv->command(u);
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    const BoardSnapshot s = arm.board->snapshot();
    DOUBLES_EQUAL(1.5, s.u[0], 1.5 / 250);   // 25 % of 1023 = 256 units
    DOUBLES_EQUAL(-1.0, s.u[1], 1.0 / 250);
    const BoardSnapshot before = arm.board->snapshot();
    arm.drv->poll(now_ns());
    const BoardSnapshot after = arm.board->snapshot();
    CHECK(arm.drv->latest(st));
    CHECK_FALSE(arm.drv->faults().has(kFaultNotEnabled));
    CHECK_FALSE(arm.drv->faults().has(kFaultNoResponse));
    // The readings follow the plant in the RX-28's units (0.29 deg): each lies between the
    // board's true angle before and after the transaction, give or take two units.
    for (int j : {0, 2}) {
        const double lo = std::min(before.x[j], after.x[j]) - 2 * rx28::kRadPerPosUnit;
        const double hi = std::max(before.x[j], after.x[j]) + 2 * rx28::kRadPerPosUnit;
        CHECK(st.x[j] >= lo && st.x[j] <= hi);
    }
    CHECK(st.x[1] > 0.1);
    CHECK(st.x[3] < -0.1);
    // On a loaded machine an answer may come after the timeout (then it is dropped, cut off or
    // arrives during the next servo's transaction). Without a timeout a clean line has no errors.
    const DriverCounters& c = arm.drv->counters();
    CHECK(c.no_response > 0 || c.decode_error_total() == 0);
}

TEST(DynamixelDriver, one_control_step_moves_54_bytes) {
    twolink::Plant plant;
    Arm arm(plant);
    arm.drv->enable();
    arm.drv->poll(now_ns());  // the first poll after enable() also checks nothing yet
    const uint64_t tx = arm.drv->bytes_tx(), rx = arm.drv->bytes_rx();
    const double u[2] = {0.1, 0.1};
    arm.drv->command(u);
    // Two READs of 8 bytes, two status packets of 12, one SYNC WRITE of 14 (docs/protocols.md).
    CHECK_EQUAL(16u, tx);
    CHECK_EQUAL(24u, rx);
    CHECK_EQUAL(30u, arm.drv->bytes_tx());
    // For the record (not asserted: timing on a shared VM is the machine's, not the code's):
    // wall time of one step's transactions over the pty, where the line has no baud-rate limit.
    const int64_t t0 = now_ns();
    for (int i = 0; i < 20; ++i) {
        arm.drv->poll(now_ns());
        arm.drv->command(u);
    }
    char msg[96];
    std::snprintf(msg, sizeof msg, "dynamixel step over a pty: %.0f us (54 bytes = 540 us at 1 Mbit/s on a wire)",
                  (now_ns() - t0) / 20 / 1e3);
    UT_PRINT(msg);
}

TEST(DynamixelDriver, reset_request_puts_the_simulated_arm_into_a_state) {
    twolink::Plant plant;
    Arm arm(plant);
    const double x[4] = {0.5, 0.0, -0.3, 0.0};
    CHECK(arm.drv->request_reset(x));
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
    arm.drv->poll(now_ns());
    BoardState st;
    CHECK(arm.drv->latest(st));
    DOUBLES_EQUAL(0.5, st.x[0], 0.02);
    DOUBLES_EQUAL(-0.3, st.x[2], 0.02);
}

TEST(DynamixelDriver, stalls_corruption_and_reboots_are_seen_and_counted) {
    twolink::Plant plant;
    Arm arm(plant);
    arm.drv->enable();
    arm.board->knobs().corrupt_fraction.store(1.0);
    arm.drv->poll(now_ns());
    CHECK(arm.drv->counters().decode_errors[static_cast<int>(DecodeError::BadChecksum)] >= 1);
    CHECK_FALSE(arm.drv->latest(*std::make_unique<BoardState>()));
    arm.board->knobs().corrupt_fraction.store(0.0);
    arm.board->knobs().stall.store(true);
    for (int i = 0; i < 5; ++i) arm.drv->poll(now_ns());
    CHECK(arm.drv->faults().has(kFaultNoResponse));
    CHECK(arm.drv->faults().has(kFaultStale));
    CHECK(arm.drv->counters().no_response >= 10);
    arm.board->knobs().stall.store(false);
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
    arm.board->knobs().reboot_requests.store(1);
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
    for (uint32_t i = 0; i < dynamixel::Driver::kCheckEvery + 1; ++i) arm.drv->poll(now_ns());
    CHECK(arm.drv->faults().has(kFaultRebooted));
    CHECK(arm.drv->faults().has(kFaultNotEnabled));
    CHECK_EQUAL(1u, arm.drv->counters().reboots_seen);
    arm.drv->enable();
    for (uint32_t i = 0; i < dynamixel::Driver::kCheckEvery + 1; ++i) arm.drv->poll(now_ns());
    CHECK_FALSE(arm.drv->faults().has(kFaultRebooted));
    CHECK_FALSE(arm.drv->faults().has(kFaultNotEnabled));
}

namespace {
// Sends raw bytes on the controller's side of the pty and collects what comes back in 100 ms.
std::size_t raw_transaction(hal::SerialPort& port, const uint8_t* req, std::size_t n, uint8_t* out, std::size_t cap) {
    CHECK_EQUAL(static_cast<ssize_t>(n), port.write(req, n));
    std::size_t got = 0;
    const int64_t deadline = now_ns() + 100'000'000;
    while (got < cap && now_ns() < deadline) {
        const ssize_t r = port.read(out + got, cap - got, 10'000);
        if (r > 0) got += static_cast<std::size_t>(r);
    }
    return got;
}
}  // namespace

TEST(DynamixelDriver, an_instruction_with_a_bad_checksum_is_answered_with_the_checksum_error_bit) {
    twolink::Plant plant;
    Arm arm(plant);
    // READ of present position from servo 1 with a wrong checksum (the right one is 0xD2).
    const uint8_t bad[8] = {0xFF, 0xFF, 0x01, 0x04, 0x02, 0x24, 0x02, 0x00};
    uint8_t reply[16];
    const std::size_t n = raw_transaction(*arm.port, bad, sizeof bad, reply, sizeof reply);
    // Status of id 1, no parameters, error = bit 4 (checksum): FF FF 01 02 10 ~(01+02+10).
    const uint8_t expect[6] = {0xFF, 0xFF, 0x01, 0x02, dynamixel::kErrChecksum, 0xEC};
    CHECK_EQUAL(sizeof expect, n);
    MEMCMP_EQUAL(expect, reply, sizeof expect);
    // Servos do not answer damaged packets addressed to others or to the broadcast id.
    const uint8_t other[8] = {0xFF, 0xFF, 0x09, 0x04, 0x02, 0x24, 0x02, 0x00};
    CHECK_EQUAL(0u, raw_transaction(*arm.port, other, sizeof other, reply, sizeof reply));
    const uint8_t bcast[8] = {0xFF, 0xFF, 0xFE, 0x04, 0x02, 0x24, 0x02, 0x00};
    CHECK_EQUAL(0u, raw_transaction(*arm.port, bcast, sizeof bcast, reply, sizeof reply));
    // The next well-formed requests get normal answers: the emulator resynchronised.
    arm.drv->poll(now_ns());
    CHECK(arm.drv->latest(*std::make_unique<BoardState>()));
}

TEST(DynamixelDriver, poll_and_command_allocate_nothing) {
    if (!rt::alloc_counting_active()) {
        UT_PRINT("skipped: no allocation counting in this build (sanitizer)");
        return;
    }
    twolink::Plant plant;
    Arm arm(plant);
    arm.drv->enable();
    const double u[2] = {0.5, -0.5};
    arm.drv->poll(now_ns());
    const rt::AllocStats a = rt::thread_alloc_stats();
    for (int i = 0; i < 30; ++i) {
        arm.drv->poll(now_ns());
        BoardState st;
        (void)arm.drv->latest(st);
        arm.drv->command(u);
    }
    const rt::AllocStats d = rt::thread_alloc_stats() - a;
    CHECK_EQUAL(0u, d.allocations());
    CHECK_EQUAL(0u, d.frees);
    CHECK(arm.drv->counters().frames_rx >= 30);
}
