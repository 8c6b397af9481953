// RX-28 emulator (device side of Dynamixel 1.0).
#include "boards/dynamixel/emulator.hpp"

#include <cmath>

#include "boards/dynamixel/rx28.hpp"

namespace rtdyna::boards::dynamixel {

Emulator::Emulator(hal::ByteStream& line, const BoardConfig& cfg, PlantPort& port)
    : line_(line), cfg_(cfg), port_(port) {
    n_ = cfg_.axes;
    for (int s = 0; s < n_; ++s) defaults(servo_[s], cfg_.axis[s].servo_id);
}

void Emulator::defaults(Servo& s, uint8_t id) noexcept {
    for (uint8_t& b : s.t) b = 0;
    s.t[rx28::kModel] = rx28::kModelNumber & 0xFF;
    s.t[rx28::kModel + 1] = rx28::kModelNumber >> 8;
    s.t[rx28::kFirmware] = 0x1C;
    s.t[rx28::kId] = id;
    s.t[rx28::kBaudRate] = 1;        // 1 Mbit/s
    s.t[rx28::kReturnDelay] = 250;   // 500 us (factory), not emulated
    s.t[rx28::kCcwAngleLimit] = 0xFF;  // 1023: joint mode by default
    s.t[rx28::kCcwAngleLimit + 1] = 0x03;
    s.t[rx28::kHighestTemp] = 80;
    s.t[rx28::kLowestVoltage] = 60;
    s.t[rx28::kHighestVoltage] = 190;
    s.t[rx28::kMaxTorque] = 0xFF;
    s.t[rx28::kMaxTorque + 1] = 0x03;
    s.t[rx28::kStatusReturnLevel] = 2;
    s.t[rx28::kAlarmLed] = 0x24;
    s.t[rx28::kAlarmShutdown] = 0x24;
    s.t[rx28::kTorqueLimit] = 0xFF;
    s.t[rx28::kTorqueLimit + 1] = 0x03;
    s.t[rx28::kPresentVoltage] = 160;
    s.t[rx28::kPresentTemperature] = 35;
    s.t[rx28::kPunch] = 32;
    s.reg_n = 0;
}

void Emulator::reboot(int64_t) noexcept {
    for (int s = 0; s < n_; ++s) defaults(servo_[s], servo_[s].t[rx28::kId] ? servo_[s].t[rx28::kId] : cfg_.axis[s].servo_id);
    parser_.reset();
    update_present();
    apply_output();
}

int Emulator::servo_index(uint8_t id) const noexcept {
    for (int s = 0; s < n_; ++s)
        if (servo_[s].t[rx28::kId] == id) return s;
    return -1;
}

void Emulator::reply(int s, uint8_t error, const uint8_t* params, std::size_t n) noexcept {
    uint8_t out[kMaxPacket];
    const std::size_t len = encode_status(servo_[s].t[rx28::kId], error, params, n, out, sizeof out);
    if (len) (void)line_.write(out, len);
}

// Returns the status error bits of the write (0: applied).
uint8_t Emulator::write_table(int s, uint8_t addr, const uint8_t* d, std::size_t n) noexcept {
    if (addr == kSimResetAddr) {
        if (n != kSimResetLen) return kErrRange;
        const int16_t ang = static_cast<int16_t>(d[0] | (d[1] << 8));
        const int16_t vel = static_cast<int16_t>(d[2] | (d[3] << 8));
        port_.reset_axis(s, ang * 1e-3, vel * 1e-3);
        return 0;
    }
    if (n == 0 || std::size_t(addr) + n > rx28::kTableSize) return kErrRange;
    for (std::size_t i = 0; i < n; ++i)
        if (!rx28::writable(static_cast<uint8_t>(addr + i))) return kErrRange;
    // Value checks of the one-byte switches.
    for (std::size_t i = 0; i < n; ++i) {
        const uint8_t a = static_cast<uint8_t>(addr + i);
        if ((a == rx28::kTorqueEnable || a == rx28::kLed) && d[i] > 1) return kErrRange;
        if (a == rx28::kId && d[i] > kMaxId) return kErrRange;
    }
    for (std::size_t i = 0; i < n; ++i) servo_[s].t[addr + i] = d[i];
    // Speeds and limits above 1023 (2047 for moving speed) are range errors on the real servo;
    // clamp so the emulation stays sane.
    if (u16(s, rx28::kMovingSpeed) > 2047) put16(s, rx28::kMovingSpeed, 2047);
    if (u16(s, rx28::kTorqueLimit) > 1023) put16(s, rx28::kTorqueLimit, 1023);
    return 0;
}

void Emulator::handle(const Packet& p) noexcept {
    ++packets_;
    const bool broadcast = p.id == kBroadcastId;
    if (p.code == uint8_t(Instr::SyncWrite)) {
        if (!broadcast || p.n < 2) return;
        const uint8_t addr = p.params[0], len = p.params[1];
        if (len == 0 || (p.n - 2) % (len + 1u) != 0) return;
        for (std::size_t k = 2; k + len + 1u <= p.n; k += len + 1u) {
            const int s = servo_index(p.params[k]);
            if (s >= 0) (void)write_table(s, addr, &p.params[k + 1], len);
        }
        return;
    }
    if (p.code == uint8_t(Instr::Action) && broadcast) {
        for (int s = 0; s < n_; ++s)
            if (servo_[s].reg_n) { (void)write_table(s, servo_[s].reg[0], servo_[s].reg + 1, servo_[s].reg_n - 1u); servo_[s].reg_n = 0; }
        return;
    }
    const int s = servo_index(p.id);
    if (s < 0) return;  // another servo's packet, or a broadcast we only act on above
    const uint8_t level = servo_[s].t[rx28::kStatusReturnLevel];
    switch (p.code) {
        case uint8_t(Instr::Ping):
            reply(s, 0, nullptr, 0);  // PING always answers
            return;
        case uint8_t(Instr::Read): {
            if (p.n != 2) { if (level >= 1) reply(s, kErrInstruction, nullptr, 0); return; }
            const uint8_t addr = p.params[0], len = p.params[1];
            if (len == 0 || std::size_t(addr) + len > rx28::kTableSize) {
                if (level >= 1) reply(s, kErrRange, nullptr, 0);
                return;
            }
            if (level >= 1) reply(s, 0, &servo_[s].t[addr], len);
            return;
        }
        case uint8_t(Instr::Write): {
            const uint8_t err = p.n >= 2 ? write_table(s, p.params[0], p.params + 1, p.n - 1u) : kErrInstruction;
            if (level >= 2) reply(s, err, nullptr, 0);
            return;
        }
        case uint8_t(Instr::RegWrite): {
            uint8_t err = p.n >= 2 ? 0 : kErrInstruction;
            if (!err) {
                for (uint8_t i = 0; i < p.n; ++i) servo_[s].reg[i] = p.params[i];
                servo_[s].reg_n = p.n;
                servo_[s].t[rx28::kRegistered] = 1;
            }
            if (level >= 2) reply(s, err, nullptr, 0);
            return;
        }
        case uint8_t(Instr::Action):
            if (servo_[s].reg_n) (void)write_table(s, servo_[s].reg[0], servo_[s].reg + 1, servo_[s].reg_n - 1u);
            servo_[s].reg_n = 0;
            servo_[s].t[rx28::kRegistered] = 0;
            if (level >= 2) reply(s, 0, nullptr, 0);
            return;
        case uint8_t(Instr::Reset): {
            const uint8_t id = servo_[s].t[rx28::kId];
            defaults(servo_[s], id);
            if (level >= 2) reply(s, 0, nullptr, 0);
            return;
        }
        default:
            if (level >= 1) reply(s, kErrInstruction, nullptr, 0);
            return;
    }
}

void Emulator::update_present() noexcept {
    double x[kMaxStateDim];
    port_.measure(x);
    for (int s = 0; s < n_; ++s) {
        put16(s, rx28::kPresentPosition, rx28::rad_to_position(x[2 * s]));
        const uint16_t sp = rx28::rad_s_to_speed(x[2 * s + 1]);
        put16(s, rx28::kPresentSpeed, sp);
        put16(s, rx28::kPresentLoad, rx28::ratio_to_load(ratio_[s]));
        servo_[s].t[rx28::kMoving] = (sp & 0x3FF) ? 1 : 0;
    }
}

void Emulator::apply_output() noexcept {
    double u[kMaxActionDim] = {};
    for (int s = 0; s < n_ && s < kMaxActionDim; ++s) {
        double r = 0;
        if (servo_[s].t[rx28::kTorqueEnable]) {
            const double limit = u16(s, rx28::kTorqueLimit) / 1023.0;
            const bool wheel = u16(s, rx28::kCwAngleLimit) == 0 && u16(s, rx28::kCcwAngleLimit) == 0;
            if (wheel) {
                r = rx28::moving_speed_to_output(u16(s, rx28::kMovingSpeed));
            } else {
                // Joint mode: a proportional servo over 64 units of error, damped by speed.
                const double err = int(u16(s, rx28::kGoalPosition) & 0x3FF) - int(u16(s, rx28::kPresentPosition));
                r = err / 64.0 - 0.02 * rx28::signed_from_dir(u16(s, rx28::kPresentSpeed));
            }
            if (r > limit) r = limit;
            if (r < -limit) r = -limit;
        }
        ratio_[s] = r;
        u[s] = r * cfg_.action_gain[s];
    }
    port_.hold(u);
}

void Emulator::service(int64_t, int wait_us) noexcept {
    update_present();
    const ssize_t n = line_.read(rx_, sizeof rx_, wait_us);
    for (ssize_t i = 0; i < n; ++i) {
        Packet p;
        DecodeError e = DecodeError::None;
        const auto r = parser_.push(rx_[i], p, e);
        if (r == Parser::Result::Complete) {
            handle(p);
        } else if (r == Parser::Result::Error) {
            ++rx_errors_;
            // The RX-28 answers an instruction packet with a wrong checksum with a status packet
            // carrying error bit 4, checksum (RX-28 manual, section 3), unless status return is off.
            const int s = e == DecodeError::BadChecksum ? servo_index(parser_.last_id()) : -1;
            if (s >= 0 && servo_[s].t[rx28::kStatusReturnLevel] >= 1) reply(s, kErrChecksum, nullptr, 0);
        }
    }
    apply_output();
}

}  // namespace rtdyna::boards::dynamixel
