#include "hal/bus_spec.hpp"

#include <cstdlib>
#include <vector>

#include "hal/loopback_bus.hpp"
#include "hal/pty.hpp"
#include "hal/slcan_bus.hpp"
#include "hal/socketcan.hpp"

namespace rtdyna::hal {
namespace {

constexpr const char* kCanForms =
    "expected loopback, vcan0 / can0 / socketcan:can0[,fd], slcan:/dev/ttyACM0[@115200][,S6] or slcan:pty";
constexpr const char* kSerialForms = "expected serial:/dev/ttyUSB0[@1000000][,rs485] or serial:pty";

Error bad(const std::string& spec, const std::string& why, const char* forms) {
    return {ErrorCode::BadSpec, "bad bus spec '" + spec + "': " + why + "; " + forms};
}

std::vector<std::string> split(const std::string& s, char sep) {
    std::vector<std::string> parts;
    std::size_t start = 0;
    for (;;) {
        const std::size_t p = s.find(sep, start);
        parts.push_back(s.substr(start, p == std::string::npos ? std::string::npos : p - start));
        if (p == std::string::npos) return parts;
        start = p + 1;
    }
}

bool parse_uint(const std::string& s, uint32_t& v) {
    if (s.empty() || s.size() > 9) return false;
    uint32_t r = 0;
    for (char c : s) {
        if (c < '0' || c > '9') return false;
        r = r * 10 + static_cast<uint32_t>(c - '0');
    }
    v = r;
    return true;
}

bool valid_ifname(const std::string& s) {
    if (s.empty() || s.size() > 15) return false;
    for (char c : s)
        if (!((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '-' || c == '.'))
            return false;
    return true;
}

// "path[@baud]" -> path, baud. False with why on a bad baud.
bool split_baud(const std::string& s, std::string& path, uint32_t& baud, std::string& why) {
    const std::size_t at = s.rfind('@');
    path = s.substr(0, at);
    if (at == std::string::npos) return true;
    if (!parse_uint(s.substr(at + 1), baud) || baud == 0) {
        why = "baud rate '" + s.substr(at + 1) + "' is not a positive number";
        return false;
    }
    return true;
}

// The kernel's reason, with the interface it was about. Any word that is not another bus kind
// parses as an interface name, so when the kernel has no CAN or no such interface the name is
// as likely a typo as a missing interface: the accepted forms go with it.
Error socketcan_open_error(const std::string& name, const Error& e) {
    const bool maybe_typo = e.code == ErrorCode::NoCanSupport || e.code == ErrorCode::NoSuchInterface;
    return {e.code, "cannot open SocketCAN interface '" + name + "': " + e.message + (maybe_typo ? std::string("; ") + kCanForms : "")};
}

}  // namespace

Error parse_can_spec(const std::string& spec, CanSpec& out) {
    out = CanSpec{};
    if (spec.empty()) return bad(spec, "empty", kCanForms);
    if (spec == "loopback" || spec.rfind("loopback:", 0) == 0) {
        out.kind = CanSpec::Kind::Loopback;
        out.device = spec.size() > 9 ? spec.substr(9) : "";
        return {};
    }
    if (spec.rfind("slcan:", 0) == 0) {
        out.kind = CanSpec::Kind::Slcan;
        const std::vector<std::string> parts = split(spec.substr(6), ',');
        std::string why;
        if (!split_baud(parts[0], out.device, out.baud, why)) return bad(spec, why, kCanForms);
        if (out.device.empty()) return bad(spec, "no serial device after slcan:", kCanForms);
        if (out.device != "pty" && out.device[0] != '/') return bad(spec, "the device must be an absolute path or pty", kCanForms);
        for (std::size_t i = 1; i < parts.size(); ++i) {
            const std::string& o = parts[i];
            if (o.size() == 2 && o[0] == 'S' && o[1] >= '0' && o[1] <= '8') out.bitrate_code = o[1] - '0';
            else if (o == "adapter") out.adapter = true;
            else if (o == "nowait") out.wait_replies = false;
            else if (o == "noopen") out.send_open = false;
            else return bad(spec, "unknown SLCAN option '" + o + "' (S0..S8, adapter, nowait, noopen)", kCanForms);
        }
        return {};
    }
    std::string rest = spec;
    if (spec.rfind("socketcan:", 0) == 0) rest = spec.substr(10);
    else if (spec.find(':') != std::string::npos)
        return bad(spec, "unknown bus kind '" + spec.substr(0, spec.find(':')) + "'", kCanForms);
    const std::vector<std::string> parts = split(rest, ',');
    out.kind = CanSpec::Kind::SocketCan;
    out.device = parts[0];
    if (!valid_ifname(out.device))
        return bad(spec, "'" + out.device + "' is not a network interface name (1-15 of [A-Za-z0-9_.-])", kCanForms);
    for (std::size_t i = 1; i < parts.size(); ++i) {
        if (parts[i] == "fd") out.fd = true;
        else return bad(spec, "unknown SocketCAN option '" + parts[i] + "' (fd)", kCanForms);
    }
    return {};
}

Error parse_serial_spec(const std::string& spec, SerialSpec& out) {
    out = SerialSpec{};
    if (spec.rfind("serial:", 0) != 0) return bad(spec, "it does not start with serial:", kSerialForms);
    const std::vector<std::string> parts = split(spec.substr(7), ',');
    std::string why;
    if (!split_baud(parts[0], out.device, out.baud, why)) return bad(spec, why, kSerialForms);
    if (out.device.empty()) return bad(spec, "no device after serial:", kSerialForms);
    if (out.device != "pty" && out.device[0] != '/') return bad(spec, "the device must be an absolute path or pty", kSerialForms);
    for (std::size_t i = 1; i < parts.size(); ++i) {
        if (parts[i] == "rs485") out.rs485 = true;
        else return bad(spec, "unknown serial option '" + parts[i] + "' (rs485)", kSerialForms);
    }
    return {};
}

Result<CanBus> open_can(const std::string& spec, LoopbackBus* loopback, OpenInfo* info) {
    CanSpec s;
    if (Error e = parse_can_spec(spec, s); e.code != ErrorCode::None) return e;
    return open_can(s, loopback, info);
}

Result<CanBus> open_can(const CanSpec& s, LoopbackBus* loopback, OpenInfo* info) {
    OpenInfo local;
    OpenInfo& inf = info != nullptr ? *info : local;
    switch (s.kind) {
        case CanSpec::Kind::Loopback: {
            if (loopback == nullptr)
                return {ErrorCode::NeedsLoopback, "bus spec 'loopback' needs an in-process LoopbackBus (only the embedded run has one)"};
            auto ep = loopback->connect(s.device);
            if (!ep) return ep.error();
            inf.description = "loopback endpoint " + std::to_string(ep->slot()) + (s.device.empty() ? "" : " (" + s.device + ")");
            return std::unique_ptr<CanBus>(ep.release());
        }
        case CanSpec::Kind::SocketCan: {
            SocketCanConfig c;
            c.fd = s.fd;
            auto bus = SocketCanBus::open(s.device, c);
            if (!bus) return socketcan_open_error(s.device, bus.error());
            inf.description = "SocketCAN " + s.device + (s.fd ? " (CAN FD)" : "");
            return std::unique_ptr<CanBus>(bus.release());
        }
        case CanSpec::Kind::Slcan: {
            std::unique_ptr<ByteStream> stream;
            std::string where = s.device;
            if (s.device == "pty") {
                auto pty = Pty::open();
                if (!pty) return pty.error();
                inf.pty_slave_path = pty->slave_path();
                where = "pty " + pty->slave_path();
                stream = pty.release();
            } else {
                auto port = SerialPort::open(s.device, SerialConfig{s.baud});
                if (!port) return port.error();
                stream = port.release();
            }
            SlcanConfig c;
            c.role = s.adapter ? SlcanConfig::Role::Adapter : SlcanConfig::Role::Host;
            c.bitrate_code = s.bitrate_code;
            c.send_open = s.send_open;
            // A pty we just made has nobody on its other side yet: the opening commands wait in
            // the pty's buffer for the adapter that attaches later.
            if (!s.wait_replies || s.device == "pty") c.reply_timeout_ms = 0;
            c.name = s.device == "pty" ? inf.pty_slave_path : s.device;
            auto bus = SlcanBus::open(std::move(stream), c);
            if (!bus) return bus.error();
            inf.description = std::string("SLCAN ") + (s.adapter ? "adapter" : "host") + " on " + where +
                              (s.device == "pty" ? "" : " @" + std::to_string(s.baud)) + ", S" + std::to_string(s.bitrate_code);
            return std::unique_ptr<CanBus>(bus.release());
        }
    }
    return {ErrorCode::BadSpec, "bad bus spec: unknown kind"};
}

Result<SerialPort> open_serial(const std::string& spec) {
    SerialSpec s;
    if (Error e = parse_serial_spec(spec, s); e.code != ErrorCode::None) return e;
    if (s.device == "pty") return {ErrorCode::BadSpec, "serial:pty is a pty master, not a serial port: use open_stream"};
    SerialConfig c;
    c.baud = s.baud;
    c.rs485.enabled = s.rs485;
    return SerialPort::open(s.device, c);
}

Result<ByteStream> open_stream(const std::string& spec, OpenInfo* info) {
    SerialSpec s;
    if (Error e = parse_serial_spec(spec, s); e.code != ErrorCode::None) return e;
    if (s.device == "pty") {
        auto pty = Pty::open();
        if (!pty) return pty.error();
        if (info != nullptr) {
            info->pty_slave_path = pty->slave_path();
            info->description = "pty master (other side: " + pty->slave_path() + ")";
        }
        return std::unique_ptr<ByteStream>(pty.release());
    }
    auto port = open_serial(spec);
    if (!port) return port.error();
    if (info != nullptr) info->description = "serial " + s.device + " @" + std::to_string(s.baud) + (s.rs485 ? " RS-485" : "");
    return std::unique_ptr<ByteStream>(port.release());
}

}  // namespace rtdyna::hal
