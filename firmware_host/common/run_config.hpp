#pragma once
// The settings of one rtdyna run: which board on which bus, how to learn, the board's safety
// limits, the watchdog, the reset and the persistence. Filled in three layers, later wins:
//   built-in defaults of the board  <  TOML files (--config, in order)  <  command-line flags.
// Setup code only (allocates, may be slow); the control thread reads a finished Config.
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "learner/dyna_options.hpp"
#include "learner/llfqi.hpp"
#include "learner/lwr_model.hpp"
#include "learner/problem.hpp"

namespace rtdyna::fw {

enum class Algo : uint8_t { Dyna, Sarsa, Llfqi };
enum class OnFault : uint8_t { Wait, Exit };  // after a watchdog fault: wait for recovery, or stop

inline constexpr double kUnlimited = std::numeric_limits<double>::infinity();
inline constexpr int kMaxJoints = learner::kMaxStateDim / 2;  // state = [pos, vel] per joint

// The shortest base tick (--tick-us, [run] tick_us) a run accepts. One tick drains the bus, steps
// the watchdog and on an acting tick runs the SARSA step and sends the command: tens of
// microseconds on the reference 2-core VM (wake-to-command p99 14-50 us), on top of a wake-up
// latency of 20-50 us (p50). A shorter tick cannot be met: every tick overruns and the loop only
// runs late (1 us: 999 999 overruns in 1 000 000 ticks, no episode).
inline constexpr int kMinTickUs = 100;
// "" for a tick_us the run accepts (0, or kMinTickUs and more); else why not ("V is below..."),
// for the caller to put after the flag or the key and file.
std::string tick_us_problem(int64_t tick_us);
// Planning threads per algorithm. DYNA: the LWR model has kMaxReaders reader slots, one of them the
// model thread's (learner/dyna.cpp); LLFQI: make_llfqi's 1 to kMaxEvaluators (learner/llfqi.hpp).
inline constexpr int kMaxDynaPlanners = learner::LwrConfig::kMaxReaders - 1;
inline constexpr int kMinLlfqiEvaluators = 1;
inline constexpr int kMaxLlfqiEvaluators = learner::LlfqiConfig::kMaxEvaluators;

// Limits of a board. The state of every rig is [position, velocity] per joint (pendulum: [theta,
// theta_dot]; cart-pole: [x, x_dot, theta, theta_dot]), so limits are given per joint.
struct LimitsConfig {
    // How many entries of the arrays the board has (apply_board_defaults): a file gives exactly
    // these many, so a limit can never be left at a default by a short array or meant for an
    // actuator the board does not have.
    int actuators = learner::kMaxActionDim;
    int joints = kMaxJoints;
    std::array<double, learner::kMaxActionDim> command_max{kUnlimited, kUnlimited};  // |u| per actuator
    std::array<double, kMaxJoints> position_min{-kUnlimited, -kUnlimited, -kUnlimited};
    std::array<double, kMaxJoints> position_max{kUnlimited, kUnlimited, kUnlimited};
    std::array<double, kMaxJoints> velocity_max{kUnlimited, kUnlimited, kUnlimited};  // |v|
    // Reward of the step that hits a limit. NaN: the task's own penalty (or its plain reward).
    double penalty = std::numeric_limits<double>::quiet_NaN();
};

struct WatchdogConfig {
    int stale_cycles = 3;             // no fresh state for this many cycles -> fault StateStale
    double heartbeat_timeout_s = 0.5; // no heartbeat for this long -> HeartbeatLost (0: not watched)
    OnFault on_fault = OnFault::Wait;
    double recovery_timeout_s = 10.0; // Wait: give up (exit 1) after this long (0: wait forever)
    int recovery_cycles = 10;         // fresh states with no fault between before learning resumes
    bool use_estop = false;           // on a fault send the drive's e-stop instead of a zero command
};

// Bringing a rig back to the task's start state between episodes.
struct ResetConfig {
    double timeout_s = 5.0;         // not there by then: named error ResetTimeout
    double settle_velocity = 0.05;  // rad/s (or m/s): "at rest" below this
    double settle_position = 0.05;  // distance to the start state counted as "there"
    double kp = 2.0, kd = 0.2;      // PD reset controller on the joints of a real rig
};

// Optional overrides of the task's Table I parameters (unset: the task's values).
struct LearnerOverrides {
    std::optional<double> gamma, lambda, alpha, epsilon;
    std::optional<double> planning_alpha_ratio;  // planning alpha = ratio * alpha (paper: 0.1)
    // What of a test trial's experience DYNA's model gets (learn's --model-from-tests): none (the
    // default), its start state, or its start state and transitions. Not a Table I parameter.
    learner::TestTrialData model_from_tests = learner::TestTrialData::none;
};

struct RunSettings {
    std::string board = "pendulum";
    std::string bus = "loopback";     // loopback | vcan0 | slcan:/dev/tty... | serial:/dev/tty...
    Algo algo = Algo::Dyna;
    int planners = -1;                // -1: every core but the control core
    int cpu = -1;                     // -1: the last core
    int prio = 80;                    // SCHED_FIFO priority 1..99
    double duration_s = 60.0;         // 0: until a signal
    int tick_us = 0;                  // 0: one tick per control step; else a faster base tick
    std::string log_dir = "rtdyna-log";
    std::string resume;               // checkpoint to continue from ("" none)
    std::string summary_json;         // write the summary as JSON here ("" none)
    uint64_t seed = 1;
    bool best_effort = false;         // run without SCHED_FIFO/mlockall, figures marked
    double checkpoint_every_s = 10.0; // 0: only at exit
    int test_every = 1;               // a test trial (epsilon = 0) after every N learning trials
    double rise_threshold = std::numeric_limits<double>::quiet_NaN();  // NaN: the task's
    int node_id = 1;                  // the board's node id on the bus
    double control_step_s = 0.0;      // 0: the task's control step (Table I / Section V)
    int table_bits = 22;              // weight table of 2^bits floats (hashed tile coding)
    std::string board_config;         // boards/ TOML: protocol, ids, scaling, timing ("" defaults)
    // A virtual board of the task's plant in this process, on the pty's other side (slcan:pty,
    // serial:pty): the whole serial path through the kernel's tty layer, one program. On
    // loopback the virtual board is always there.
    bool virtual_board = false;
};

struct Config {
    RunSettings run;
    LimitsConfig limits;
    WatchdogConfig watchdog;
    ResetConfig reset;
    LearnerOverrides learner;
};

// A named configuration error: which key, in which file (or flag), what is wrong.
struct ConfigError {
    enum class Kind : uint8_t {
        FileUnreadable, Syntax, UnknownKey, WrongType, OutOfRange, BadValue, UnknownBoard
    };
    Kind kind;
    std::string message;  // one line, names the key and the file
};
const char* to_string(ConfigError::Kind k) noexcept;
const char* to_string(Algo a) noexcept;
std::optional<Algo> parse_algo(const std::string& s) noexcept;

// The built-in defaults for a board name (limits from the paper's tasks). Unknown board: error.
std::optional<ConfigError> apply_board_defaults(Config& cfg, const std::string& board);

// Whether --virtual-board means anything on this bus: a pty (slcan:pty, serial:pty), whose
// other side the virtual board takes. On loopback the virtual board is always there; on any
// other bus the board is the rig itself.
bool bus_takes_virtual_board(const std::string& bus) noexcept;

// The board named in a TOML text ([run] board), without applying anything; "" when absent.
std::optional<std::string> peek_board(const std::string& toml_text);

// Apply a TOML text onto cfg. source names the file in messages. Every key must be known;
// types and ranges are checked. On error cfg may be partly changed (callers discard it).
std::optional<ConfigError> apply_toml(Config& cfg, const std::string& toml_text, const std::string& source);
std::optional<ConfigError> apply_toml_file(Config& cfg, const std::string& path);

// The file layers: the board's defaults first (board = board_override if given, else the last
// file naming one, else cfg's), then every file in order. A board named differently by the
// files and the flag: the flag wins (its defaults, and cfg.run.board).
std::optional<ConfigError> load_config(Config& cfg, const std::vector<std::string>& files,
                                       const std::optional<std::string>& board_override);

// Cross-field checks after all layers (e.g. tick_us divides the control step, planners within
// the algorithm's limits), and that the --summary-json file can be written: before the run.
std::optional<ConfigError> validate(const Config& cfg);

}  // namespace rtdyna::fw
