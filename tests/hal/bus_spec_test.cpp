#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <string>
#include <thread>

#include "hal/bus_spec.hpp"
#include "hal/loopback_bus.hpp"
#include "hal/slcan_bus.hpp"
#include "hal/socketcan.hpp"

#include <CppUTest/TestHarness.h>

using namespace rtdyna::hal;

// An emulator (qemu-user) without the termios2 ioctls: rates above 460800 cannot be read back.
inline bool no_termios2(const rtdyna::hal::SerialPort& p) {
    errno = 0;
    return rtdyna::hal::detail::get_baud(p.fd()) == 0 && errno == ENOSYS;
}

TEST_GROUP(BusSpec){};

TEST(BusSpec, every_documented_can_form_parses) {
    CanSpec s;
    CHECK(parse_can_spec("loopback", s).code == ErrorCode::None);
    CHECK(s.kind == CanSpec::Kind::Loopback);
    CHECK(parse_can_spec("loopback:board", s).code == ErrorCode::None);
    STRCMP_EQUAL("board", s.device.c_str());
    CHECK(parse_can_spec("vcan0", s).code == ErrorCode::None);
    CHECK(s.kind == CanSpec::Kind::SocketCan);
    STRCMP_EQUAL("vcan0", s.device.c_str());
    CHECK(parse_can_spec("socketcan:can1,fd", s).code == ErrorCode::None);
    CHECK(s.fd);
    STRCMP_EQUAL("can1", s.device.c_str());
    CHECK(parse_can_spec("slcan:/dev/ttyACM0", s).code == ErrorCode::None);
    CHECK(s.kind == CanSpec::Kind::Slcan);
    CHECK_EQUAL(115200u, s.baud);
    CHECK_EQUAL(6, s.bitrate_code);
    CHECK(!s.adapter);
    CHECK(parse_can_spec("slcan:/dev/ttyUSB1@921600,S8,nowait", s).code == ErrorCode::None);
    STRCMP_EQUAL("/dev/ttyUSB1", s.device.c_str());
    CHECK_EQUAL(921600u, s.baud);
    CHECK_EQUAL(8, s.bitrate_code);
    CHECK(!s.wait_replies);
    CHECK(parse_can_spec("slcan:pty,adapter,S4", s).code == ErrorCode::None);
    CHECK(s.adapter);
    STRCMP_EQUAL("pty", s.device.c_str());
}

TEST(BusSpec, malformed_specs_are_named_errors_that_say_what_was_expected) {
    const char* bad[] = {"", "foo:bar", "slcan:", "slcan:/dev/x@abc", "slcan:/dev/x@0", "slcan:/dev/x,S9",
                         "slcan:ttyACM0", "vcan0,xx", "an-interface-name-too-long", "vc an0", "slcan:/dev/x,bogus"};
    for (const char* b : bad) {
        CanSpec s;
        const Error e = parse_can_spec(b, s);
        CHECK_TEXT(e.code == ErrorCode::BadSpec, b);
        CHECK_TEXT(e.message.find("expected") != std::string::npos, b);
        CHECK_TEXT(e.message.find('\n') == std::string::npos, b);
    }
    SerialSpec ss;
    CHECK(parse_serial_spec("serial:/dev/ttyUSB0@1000000,rs485", ss).code == ErrorCode::None);
    CHECK(ss.rs485);
    CHECK_EQUAL(1000000u, ss.baud);
    CHECK(parse_serial_spec("serial:/dev/ttyUSB0", ss).code == ErrorCode::None);
    CHECK_EQUAL(1000000u, ss.baud);
    CHECK(parse_serial_spec("/dev/ttyUSB0", ss).code == ErrorCode::BadSpec);
    CHECK(parse_serial_spec("serial:/dev/ttyUSB0,rs232", ss).code == ErrorCode::BadSpec);
    CHECK(parse_serial_spec("serial:/dev/ttyUSB0@fast", ss).code == ErrorCode::BadSpec);
}

TEST(BusSpec, loopback_needs_a_bus_and_then_connects_endpoints) {
    CHECK(open_can("loopback").code() == ErrorCode::NeedsLoopback);
    LoopbackBus bus;
    OpenInfo info;
    auto a = open_can("loopback:controller", &bus, &info);
    auto b = open_can("loopback:board", &bus);
    CHECK(a.ok() && b.ok());
    CHECK(info.description.find("controller") != std::string::npos);
    CanFrame f;
    f.id = 5;
    CHECK(a->send(f));
    CanFrame out[2];
    CHECK_EQUAL(1u, b->drain(out, 2));
}

TEST(BusSpec, socketcan_specs_give_the_kernels_one_line_error_or_a_bus) {
    std::string reason;
    const char* env = std::getenv("RTDYNA_VCAN");
    if (!SocketCanBus::kernel_has_can(&reason)) {
        auto bus = open_can("vcan0");
        CHECK(bus.code() == ErrorCode::NoCanSupport);
        CHECK(bus.message().rfind("cannot open SocketCAN interface 'vcan0': no CAN support in this kernel (socket(AF_CAN): ", 0) == 0);
    } else if (env != nullptr && *env != '\0') {
        OpenInfo info;
        auto bus = open_can(env, nullptr, &info);
        CHECK_TEXT(bus.ok(), bus.message().c_str());
        CHECK(info.description.find(env) != std::string::npos);
    }
}

TEST(BusSpec, a_name_that_opens_no_interface_is_named_with_the_accepted_forms) {
    // Any word parses as an interface name: a typo met the kernel's reason alone.
    auto bus = open_can("nope");
    CHECK(!bus.ok());
    if (bus.code() == ErrorCode::NoCanSupport || bus.code() == ErrorCode::NoSuchInterface) {
        CHECK_TEXT(bus.message().find("'nope'") != std::string::npos, bus.message().c_str());
        CHECK_TEXT(bus.message().find("expected loopback") != std::string::npos, bus.message().c_str());
        CHECK_TEXT(bus.message().find('\n') == std::string::npos, bus.message().c_str());
    }
}

TEST(BusSpec, an_slcan_pty_adapter_and_an_slcan_host_on_its_slave_talk) {
    OpenInfo info;
    auto adapter = open_can("slcan:pty,adapter", nullptr, &info);
    CHECK_TEXT(adapter.ok(), adapter.message().c_str());
    CHECK(info.pty_slave_path.rfind("/dev/pts/", 0) == 0);
    std::atomic<bool> done{false};
    std::thread t([&] {
        CanFrame sink[4];
        while (!done) {
            (void)adapter->drain(sink, 4);
            std::this_thread::sleep_for(std::chrono::microseconds(200));
        }
    });
    auto host = open_can("slcan:" + info.pty_slave_path + "@1000000,S5");
    done = true;
    t.join();
    CHECK_TEXT(host.ok(), host.message().c_str());
    auto* a = static_cast<SlcanBus*>(adapter.get());
    CHECK(a->channel_open());
    CHECK_EQUAL(5, a->bitrate_code());
    CanFrame f;
    f.id = 0x321;
    f.dlc = 1;
    f.data[0] = 0x5A;
    CHECK(host->send(f));
    CanFrame out[2];
    std::size_t got = 0;
    for (int i = 0; i < 1000 && got == 0; ++i) {
        got = adapter->drain(out, 2);
        if (got == 0) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    CHECK_EQUAL(1u, got);
    CHECK_EQUAL(0x5A, out[0].data[0]);
    CHECK(open_can("slcan:/dev/ttyRTDYNA-none").code() == ErrorCode::NoSuchDevice);
}

TEST(BusSpec, serial_specs_open_ports_and_ptys) {
    CHECK(open_serial("serial:/dev/ttyRTDYNA-none@57600").code() == ErrorCode::NoSuchDevice);
    CHECK(open_serial("serial:pty").code() == ErrorCode::BadSpec);
    OpenInfo info;
    auto master = open_stream("serial:pty", &info);
    CHECK(master.ok());
    auto port = open_serial("serial:" + info.pty_slave_path + "@1000000");
    CHECK_TEXT(port.ok(), port.message().c_str());
    // qemu-user passes neither TCGETS2 nor B1000000 through: the rate cannot be read back there.
    if (!no_termios2(*port)) CHECK_EQUAL(1000000u, port->baud());
    const uint8_t b[3] = {0xFF, 0xFF, 0x01};
    CHECK_EQUAL(3, port->write(b, 3));
    uint8_t in[3];
    ssize_t got = 0;
    for (int i = 0; i < 100 && got < 3; ++i) {
        const ssize_t r = master->read(in + got, 3 - static_cast<std::size_t>(got), 10000);
        if (r > 0) got += r;
    }
    CHECK_EQUAL(3, got);
    MEMCMP_EQUAL(b, in, 3);
    port = Result<SerialPort>(ErrorCode::None, "");  // close it (TIOCEXCL) before reopening
    auto rs = open_serial("serial:" + info.pty_slave_path + ",rs485");
    CHECK(rs.code() == ErrorCode::Rs485Unsupported);
}
