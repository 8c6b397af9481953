#pragma once
// The rig the controller talks to: a bus (or serial line), the board driver for the board's
// protocol, and, for --bus loopback (or a pty with --virtual-board), a virtual board (the vplant
// code) running as a thread in this process on the other end of the bus. Setup code.
#include <atomic>
#include <memory>
#include <thread>
#include <string>

#include "boards/board.hpp"
#include "boards/board_config.hpp"
#include "boards/virtual/virtual_board.hpp"
#include "firmware_host/common/run_config.hpp"
#include "firmware_host/common/task_registry.hpp"
#include "hal/byte_stream.hpp"
#include "hal/can_bus.hpp"
#include "hal/loopback_bus.hpp"

namespace rtdyna::fw {

struct Rig {
    // Declaration order = reverse destruction order: the board thread and the driver go before
    // the endpoints, the endpoints before the bus.
    std::unique_ptr<hal::LoopbackBus> loopback;
    std::unique_ptr<hal::CanBus> can;                  // controller side
    std::unique_ptr<hal::LoopbackEndpoint> board_end;  // virtual board side (loopback only)
    std::unique_ptr<hal::CanBus> board_can;            // virtual board side of an SLCAN pty
    std::unique_ptr<hal::ByteStream> stream;           // serial rigs
    std::unique_ptr<hal::ByteStream> board_stream;     // virtual board side of a serial pty
    std::unique_ptr<boards::VirtualBoard> vboard;
    std::unique_ptr<boards::BoardDriver> driver;
    boards::BoardConfig board;
    std::string description;
    // The virtual board's thread (ours, so that it can run SCHED_FIFO below the control thread:
    // a simulated plant must not stall because a compiler runs next to it).
    std::thread vboard_thread;
    std::atomic<bool> vboard_stop{false};
    bool vboard_fifo = false;

    Rig() = default;
    ~Rig();
    Rig(const Rig&) = delete;
    Rig& operator=(const Rig&) = delete;
    bool is_virtual() const noexcept { return vboard != nullptr; }
    // Starts / stops the virtual board's thread (idempotent). prio > 0: SCHED_FIFO if permitted.
    void start_vboard(int prio);
    void stop_vboard();
};

struct RigOptions {
    std::string board_config;      // boards:: TOML (protocol, ids, scaling, timing), "" none
    int64_t vboard_tick_ns = 1'000'000;
    int64_t state_period_ns = 0;   // 0: the board default
    bool start_vboard = true;      // start the virtual board's thread (tests may tick it)
    int vboard_prio = 70;          // SCHED_FIFO priority of that thread (0: normal scheduling)
};

// The board's wiring, scaling and timing for cfg's board on cfg's bus: its defaults for the
// bus's protocol, then opt.board_config, the node id and opt.state_period_ns. "" on success,
// else one line naming the problem. run_controller resolves it once, before anything starts, to
// check the timing against the tick, and opens the rig with it.
std::string resolve_board_config(const Config& cfg, const RigOptions& opt, boards::BoardConfig& board);

// Opens the bus given by cfg.run.bus, the driver for `board` (resolve_board_config's), and on
// loopback a virtual board of the task's plant. "" on success, else one line naming the problem.
std::string open_rig(const Config& cfg, const TaskEntry& task, const RigOptions& opt,
                     const boards::BoardConfig& board, Rig& rig);

}  // namespace rtdyna::fw
