#pragma once
// Bus and serial specs as command lines and config files write them, and factories that open
// them. Setup only (allocates, may block briefly for an SLCAN handshake); never throws: a bad or
// unopenable spec returns a Result with a named ErrorCode and a one-line message.
//
// CAN specs (open_can):
//   loopback[:name]                      an endpoint on the LoopbackBus passed in (in-process)
//   vcan0 | can0 | socketcan:can0[,fd]   SocketCAN interface (",fd": CAN FD frames on)
//   slcan:/dev/ttyACM0[@baud][,opt...]   SLCAN adapter on a serial line; baud default 115200
//        options: S0..S8 (CAN bitrate, default S6 = 500 kbit/s), adapter (we are the adapter:
//        vplant's side), nowait (do not wait for the adapter's replies), noopen (no "O")
//   slcan:pty[,opt...]                   create a pty, speak SLCAN on its master side; the slave
//                                        path to give the other program is in CanOpenInfo
// Serial specs (open_serial / open_stream):
//   serial:/dev/ttyUSB0[@baud][,rs485]   baud default 1000000 (the RX-28 bus); rs485 turns on
//                                        TIOCSRS485 direction control (error if unsupported)
//   serial:pty                           (open_stream only) create a pty, use its master side
#include <cstdint>
#include <memory>
#include <string>

#include "hal/byte_stream.hpp"
#include "hal/can_bus.hpp"
#include "hal/hal_error.hpp"
#include "hal/serial_port.hpp"

namespace rtdyna::hal {

class LoopbackBus;

struct CanSpec {
    enum class Kind : uint8_t { Loopback, SocketCan, Slcan };
    Kind kind = Kind::Loopback;
    std::string device;          // interface name, tty path, "pty", or the loopback endpoint name
    bool fd = false;             // SocketCAN: CAN FD
    uint32_t baud = 115200;      // SLCAN: serial line rate
    int bitrate_code = 6;        // SLCAN: S code
    bool adapter = false;        // SLCAN: adapter role
    bool wait_replies = true;    // SLCAN host: wait for the adapter's CR/BEL
    bool send_open = true;       // SLCAN host: send "O"
};

struct SerialSpec {
    std::string device;          // path or "pty"
    uint32_t baud = 1000000;
    bool rs485 = false;
};

// Parsers: Error{None} on success. Messages name the spec and what was expected.
Error parse_can_spec(const std::string& spec, CanSpec& out);
Error parse_serial_spec(const std::string& spec, SerialSpec& out);

// What an open made that the caller may need to print (the pty path for the other program).
struct OpenInfo {
    std::string description;     // e.g. "SocketCAN vcan0", "SLCAN host on /dev/ttyACM0 @115200, S6"
    std::string pty_slave_path;  // set for the "pty" devices
};

// loopback may be null unless the spec is "loopback" (ErrorCode::NeedsLoopback then). An
// interface that cannot be opened is named in the error, with the accepted forms when the name
// may be a typo (no CAN in the kernel, no such interface). The CanSpec form opens a parsed spec
// (a caller that sets a field the user did not write, as vplant's SLCAN adapter role).
Result<CanBus> open_can(const std::string& spec, LoopbackBus* loopback = nullptr, OpenInfo* info = nullptr);
Result<CanBus> open_can(const CanSpec& spec, LoopbackBus* loopback = nullptr, OpenInfo* info = nullptr);
Result<SerialPort> open_serial(const std::string& spec);
// Like open_serial, and also "serial:pty".
Result<ByteStream> open_stream(const std::string& spec, OpenInfo* info = nullptr);

}  // namespace rtdyna::hal
