// Per-rig wiring defaults and their validation.
#include "boards/board_config.hpp"

#include <cmath>
#include <string>

namespace rtdyna::boards {
namespace {
constexpr double kTwoPi = 6.283185307179586;
constexpr double kCountsPerRad = 4096.0 / kTwoPi;  // a 1024-line quadrature encoder
constexpr double kCartCountsPerM = 20000.0;        // 4096 counts on a 0.2048 m belt pulley turn
constexpr double kPulleyCircumference = 0.2048;    // m per motor turn (ODrive cart)
constexpr double kPulleyRadius = kPulleyCircumference / kTwoPi;
}  // namespace

const char* to_string(Protocol p) noexcept {
    switch (p) {
        case Protocol::Rig: return "rig";
        case Protocol::Odrive: return "odrive";
        case Protocol::Dynamixel: return "dynamixel";
    }
    return "?";
}

bool parse_protocol(const std::string& s, Protocol& out) noexcept {
    if (s == "rig" || s == "rigproto") { out = Protocol::Rig; return true; }
    if (s == "odrive") { out = Protocol::Odrive; return true; }
    if (s == "dynamixel") { out = Protocol::Dynamixel; return true; }
    return false;
}

bool default_board_config(const std::string& board, Protocol protocol, BoardConfig& out) {
    BoardConfig c;
    c.board = board;
    c.protocol = protocol;
    const bool can = protocol == Protocol::Rig || protocol == Protocol::Odrive;
    if (board == "pendulum" && can) {
        c.state_dim = 2; c.action_dim = 1; c.axes = 1; c.node = 1;
        c.axis[0].scale = protocol == Protocol::Rig ? kCountsPerRad : kTwoPi;
        c.action_min[0] = -3.0; c.action_max[0] = 3.0;            // V (Section V-A1)
        c.action_gain[0] = 0.0536 / 9.5;                          // K/R: Nm per V at stall
    } else if (board == "cartpole" && can) {
        c.state_dim = 4; c.action_dim = 1; c.axes = 2; c.node = 2;
        c.axis[0].scale = protocol == Protocol::Rig ? kCartCountsPerM : kPulleyCircumference;
        c.axis[1].scale = protocol == Protocol::Rig ? kCountsPerRad : kTwoPi;
        c.axis[1].odrive_node = 1;
        c.action_min[0] = -10.0; c.action_max[0] = 10.0;          // N (Section V-A4)
        c.action_gain[0] = kPulleyRadius;                         // Nm per N
    } else if (board == "cartdoublepole" && can) {
        c.state_dim = 6; c.action_dim = 1; c.axes = 3; c.node = 3;
        c.axis[0].scale = protocol == Protocol::Rig ? kCartCountsPerM : kPulleyCircumference;
        c.axis[1].scale = protocol == Protocol::Rig ? kCountsPerRad : kTwoPi;
        c.axis[2].scale = protocol == Protocol::Rig ? kCountsPerRad : kTwoPi;
        c.axis[1].odrive_node = 1;
        c.axis[2].odrive_node = 2;
        c.action_min[0] = -20.0; c.action_max[0] = 20.0;          // N (Section V-A3)
        c.action_gain[0] = kPulleyRadius;
    } else if (board == "twolink" && protocol == Protocol::Dynamixel) {
        c.state_dim = 4; c.action_dim = 2; c.axes = 2;
        c.axis[0].servo_id = 1;
        c.axis[1].servo_id = 2;
        c.axis[0].scale = c.axis[1].scale = 1.0;  // RX-28 units are fixed (rx28.hpp)
        c.action_min[0] = -1.5; c.action_max[0] = 1.5;            // Nm (Section V-A2)
        c.action_min[1] = -1.0; c.action_max[1] = 1.0;
        // The real arm used +-25 % of maximum output (Section V-B2): the simulated task's largest
        // torques are mapped onto 25 % of full output.
        c.action_gain[0] = 1.5 / 0.25;
        c.action_gain[1] = 1.0 / 0.25;
    } else {
        return false;
    }
    out = c;
    return true;
}

std::string validate(const BoardConfig& c) {
    if (c.axes < 1 || c.axes > kMaxAxes || c.state_dim != 2 * c.axes)
        return "state_dim must be 2 x axes with 1..3 axes";
    if (c.action_dim < 1 || c.action_dim > kMaxActionDim) return "action_dim must be 1 or 2";
    for (int a = 0; a < c.axes; ++a) {
        if (!(std::isfinite(c.axis[a].scale) && c.axis[a].scale > 0)) return "axis scale must be > 0";
        if (c.protocol == Protocol::Odrive && c.axis[a].odrive_node > 63) return "odrive node must be 0..63";
        if (c.protocol == Protocol::Dynamixel && c.axis[a].servo_id > 0xFD) return "servo id must be 0..253";
    }
    for (int j = 0; j < c.action_dim; ++j) {
        if (!(c.action_min[j] < c.action_max[j])) return "action_min must be below action_max";
        if (!(std::isfinite(c.action_gain[j]) && c.action_gain[j] > 0)) return "action_gain must be > 0";
    }
    if (c.protocol == Protocol::Rig && (c.node < 1 || c.node > 127)) return "rig node must be 1..127";
    if (c.state_period_ns <= 0 || c.heartbeat_period_ns <= 0 || c.watchdog_ns <= 0)
        return "periods must be > 0";
    // One late heartbeat is not a lost board.
    if (c.heartbeat_timeout_ns < 2 * c.heartbeat_period_ns)
        return "heartbeat_timeout_ms " + std::to_string(c.heartbeat_timeout_ns / 1'000'000) +
               " must be at least twice heartbeat_period_ms " + std::to_string(c.heartbeat_period_ns / 1'000'000);
    return "";
}

}  // namespace rtdyna::boards
