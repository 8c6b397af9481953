#pragma once
// How a rig's boards are wired and scaled: protocol, node / servo ids, encoder scaling, action
// limits, timing. Shared by the controller-side drivers and the virtual boards, so both ends of a
// link agree. Defaults per rig (default_board_config); a TOML file may override any field
// (load_board_config, see docs/protocols.md for the keys).
//
// Threading: setup only (plain data, copied into drivers and virtual boards at construction).
#include <cstdint>
#include <string>

#include "boards/board.hpp"

namespace rtdyna::boards {

enum class Protocol : uint8_t { Rig, Odrive, Dynamixel };
const char* to_string(Protocol p) noexcept;

struct AxisConfig {
    // Rig protocol: encoder counts per physical unit (counts/rad, counts/m).
    // ODrive: physical units per turn (2 pi for an angle, the pulley circumference for a cart).
    double scale = 4096.0 / 6.283185307179586;
    uint8_t odrive_node = 0;  // ODrive: the node whose encoder estimates carry this axis
    uint8_t servo_id = 1;     // Dynamixel: the servo of this joint
};

struct BoardConfig {
    std::string board = "pendulum";  // pendulum | twolink | cartpole | cartdoublepole
    Protocol protocol = Protocol::Rig;
    int state_dim = 2;
    int action_dim = 1;
    int axes = 1;                    // state_dim / 2: every axis is (position, velocity)
    AxisConfig axis[kMaxAxes]{};
    uint8_t node = 1;                // rig protocol node id
    // Action limits (physical units); command() clamps to them.
    double action_min[kMaxActionDim] = {-3.0, 0.0};
    double action_max[kMaxActionDim] = {3.0, 0.0};
    // ODrive: Nm at the motor per unit of action (torque = u * k; pendulum: K/R, cart: pulley radius).
    // Dynamixel: the physical action of full output (ratio = u / k; the paper's 25 % = the task's max).
    double action_gain[kMaxActionDim] = {1.0, 1.0};
    // ODrive: which node (axis) the actuated action j drives.
    uint8_t odrive_actuator_node[kMaxActionDim] = {0, 1};

    // Timing (board side and driver side).
    int64_t state_period_ns = 5'000'000;       // rig / ODrive state streaming period
    int64_t heartbeat_period_ns = 100'000'000; // board heartbeat
    int64_t watchdog_ns = 250'000'000;         // board: no command for this long -> zero + fault
    int64_t heartbeat_timeout_ns = 500'000'000;// driver: heartbeat lost after this
    uint32_t stale_limit_polls = 3;            // driver: polls without a fresh state -> stale fault
    int serial_timeout_us = 3000;              // Dynamixel: status packet timeout per transaction
    uint32_t serial_baud = 1'000'000;          // Dynamixel bus rate (documentation, pty ignores it)
};

// The defaults of each rig with the given protocol ("rig", "odrive" for the CAN rigs;
// "dynamixel" for the two-link). Returns false (and leaves out untouched) for an unknown board
// or a protocol the board does not speak.
bool default_board_config(const std::string& board, Protocol protocol, BoardConfig& out);
bool parse_protocol(const std::string& s, Protocol& out) noexcept;

// Overrides fields of cfg from a TOML file (keys in docs/protocols.md). Returns "" on success,
// else one line naming the file, key and problem. parse_board_config: the same on the file's text,
// `path` naming it in errors (fuzzed: boards/fuzz/board_config_toml_fuzz.cpp). A `protocol` other
// than cfg's starts over from that protocol's defaults of cfg.board. The file's [virtual] table
// is checked too (the same rules as load_virtual_config), though not stored in cfg.
std::string load_board_config(const std::string& path, BoardConfig& cfg);
std::string parse_board_config(const std::string& text, const std::string& path, BoardConfig& cfg);
// Checks a config for consistency (dims, scales, nodes, heartbeat timeout against its period);
// "" when fine, else the problem.
std::string validate(const BoardConfig& cfg);

}  // namespace rtdyna::boards
