#pragma once
// Dynamixel Protocol 1.0 packets (ROBOTIS RX-28 manual, section 3 "Communication Protocol" and
// section 4 "Instruction Set and Examples"), pure encoder plus a byte-stream parser.
//   instruction: FF FF id len instr p1..pN chk     len = N + 2
//   status:      FF FF id len error p1..pN chk     len = N + 2
//   chk = ~(id + len + instr/error + sum(p)) & 0xFF
// Threading: encoders are pure; a Parser belongs to one thread. Nothing allocates.
#include <cstddef>
#include <cstdint>

#include "boards/board.hpp"

namespace rtdyna::boards::dynamixel {

inline constexpr uint8_t kBroadcastId = 0xFE;
inline constexpr uint8_t kMaxId = 0xFD;
// This implementation's bound on parameters per packet: the RX-28 control table is 50 bytes and a
// SYNC WRITE to a handful of servos fits easily. Longer packets are rejected as Oversized.
inline constexpr std::size_t kMaxParams = 64;
inline constexpr std::size_t kMaxPacket = kMaxParams + 6;

enum class Instr : uint8_t {
    Ping = 0x01,
    Read = 0x02,
    Write = 0x03,
    RegWrite = 0x04,
    Action = 0x05,
    Reset = 0x06,
    SyncWrite = 0x83,
};
bool is_known(uint8_t instr) noexcept;

// Status packet error bits.
inline constexpr uint8_t kErrInputVoltage = 1u << 0;
inline constexpr uint8_t kErrAngleLimit = 1u << 1;
inline constexpr uint8_t kErrOverheating = 1u << 2;
inline constexpr uint8_t kErrRange = 1u << 3;
inline constexpr uint8_t kErrChecksum = 1u << 4;
inline constexpr uint8_t kErrOverload = 1u << 5;
inline constexpr uint8_t kErrInstruction = 1u << 6;

// ~(sum of bytes) & 0xFF over id, len, instr/error and the parameters.
uint8_t checksum(const uint8_t* from_id, std::size_t n) noexcept;

// Encoders write the whole packet into out and return its length, or 0 when it does not fit
// (cap too small or more than kMaxParams parameters).
std::size_t encode_instruction(uint8_t id, Instr instr, const uint8_t* params, std::size_t n,
                               uint8_t* out, std::size_t cap) noexcept;
std::size_t encode_status(uint8_t id, uint8_t error, const uint8_t* params, std::size_t n,
                          uint8_t* out, std::size_t cap) noexcept;
std::size_t encode_ping(uint8_t id, uint8_t* out, std::size_t cap) noexcept;
std::size_t encode_read(uint8_t id, uint8_t addr, uint8_t len, uint8_t* out, std::size_t cap) noexcept;
std::size_t encode_write(uint8_t id, uint8_t addr, const uint8_t* data, std::size_t n, uint8_t* out,
                         std::size_t cap) noexcept;
// SYNC WRITE of len bytes at addr to count servos: data holds count * len bytes, servo by servo.
std::size_t encode_sync_write(uint8_t addr, uint8_t len, const uint8_t* ids, const uint8_t* data,
                              std::size_t count, uint8_t* out, std::size_t cap) noexcept;

// One packet as parsed: for an instruction packet `code` is the instruction, for a status
// packet the error byte (the parser cannot tell them apart; the reader knows which to expect).
struct Packet {
    uint8_t id = 0;
    uint8_t code = 0;
    uint8_t n = 0;
    uint8_t params[kMaxParams] = {};
};

// Byte-stream parser. Feed every received byte to push(); it returns Complete when a packet is
// ready in `out`, Error when it discarded input (err names why), else NeedMore.
// Garbage before a header is reported once per run of garbage. flush() reports a packet cut off
// mid-way (after a read timeout) as Truncated and resets.
class Parser {
public:
    enum class Result : uint8_t { NeedMore, Complete, Error };
    Result push(uint8_t b, Packet& out, DecodeError& err) noexcept;
    // True when bytes of an unfinished packet were dropped.
    bool flush(DecodeError& err) noexcept;
    void reset() noexcept { state_ = St::Hunt; in_garbage_ = false; }
    bool idle() const noexcept { return state_ == St::Hunt; }
    // The id of the packet being parsed or just rejected: after a BadChecksum error, whom the
    // damaged packet was addressed to (an RX-28 answers it with the checksum error bit).
    uint8_t last_id() const noexcept { return cur_.id; }

private:
    enum class St : uint8_t { Hunt, Header2, Id, Len, Code, Params, Checksum };
    Result fail(uint8_t b, DecodeError e, DecodeError& err) noexcept;
    St state_ = St::Hunt;
    bool in_garbage_ = false;
    Packet cur_{};
    uint8_t len_ = 0;
    uint8_t got_ = 0;
    uint8_t sum_ = 0;
};

}  // namespace rtdyna::boards::dynamixel
