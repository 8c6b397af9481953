#pragma once
// The virtual board core: runs a Plant in real time at a fixed internal step on its own clock
// (it never waits for the controller), holds the last command (zero-order hold), and lets a
// protocol responder answer on the board's bus (rig protocol / ODrive over CAN, Dynamixel 1.0
// over a byte stream). Realism: encoder quantisation, measurement noise, transport delay.
// Fault injection: FaultKnobs (drop / corrupt frames, stall, bus-off, reboot).
//
// The same object runs as a thread inside a test, inside rtdyna on the loopback bus, or inside
// vplant on vcan / SLCAN / a pty. A test may also drive it synchronously with tick().
//
// Threading: construction and attach_*() are setup. start()/stop() from the owning thread.
// tick()/run() on the board thread only. snapshot() and knobs() from any thread.
#include <atomic>
#include <cstdint>
#include <memory>
#include <thread>

#include "boards/board_config.hpp"
#include "boards/common/plant.hpp"
#include "boards/virtual/fault_injection.hpp"
#include "boards/virtual/plant_port.hpp"
#include "hal/byte_stream.hpp"
#include "hal/can_bus.hpp"
#include "rt/rng.hpp"
#include "rt/seqlock.hpp"

namespace rtdyna::boards {

inline constexpr int kMaxDelayTicks = 255;  // measurements a board can hold back

struct VirtualConfig {
    int64_t tick_ns = 1'000'000;   // internal plant step (1 kHz)
    // Realism (0 = off).
    double encoder_cpr = 0;        // angle axes quantised to 2 pi / cpr
    double linear_counts_per_m = 0;// linear (cart) axes quantised to 1 / counts
    double pos_noise = 0;          // std dev of position noise (rad or m)
    double vel_noise = 0;          // std dev of velocity noise (rad/s or m/s)
    int64_t delay_ns = 0;          // transport delay of every measurement (<= kMaxDelayTicks ticks)
    uint64_t seed = 1;
    double initial[kMaxStateDim] = {};  // start state (task order)
};

struct BoardSnapshot {
    double x[kMaxStateDim] = {};   // true state, angles unwrapped (as the encoders count)
    double u[kMaxActionDim] = {};  // held action
    int64_t board_ns = 0;          // board clock: ticks * tick_ns
    uint64_t ticks = 0;
    uint64_t late_ticks = 0;       // real-time mode: ticks that were run late (catch-up)
    FaultCounters faults{};
};

class VirtualBoard final : public PlantPort {
public:
    VirtualBoard(const Plant& plant, const BoardConfig& board, const VirtualConfig& cfg);
    ~VirtualBoard() override;
    VirtualBoard(const VirtualBoard&) = delete;
    VirtualBoard& operator=(const VirtualBoard&) = delete;

    // Setup: the board answers on this bus / stream in cfg.protocol (must outlive the board).
    // Empty string on success, else the problem (protocol does not fit the medium).
    std::string attach_can(hal::CanBus& bus);
    std::string attach_stream(hal::ByteStream& stream);

    // Board thread: one internal step (advance the plant by tick_ns with the held input), then
    // service the protocol (wait_us as Responder::service).
    void tick(int wait_us = 0) noexcept;
    // Board thread body: tick at tick_ns on CLOCK_MONOTONIC until stop is set. Serial boards wait
    // for input between ticks, so they answer a request within microseconds, not at the next tick.
    void run(const std::atomic<bool>& stop) noexcept;
    // Owner: a thread running run(); stop() joins it. Idempotent.
    void start();
    void stop();

    FaultKnobs& knobs() noexcept { return knobs_; }
    BoardSnapshot snapshot() const noexcept { return snap_.load(); }
    const BoardConfig& board_config() const noexcept { return board_; }

    // PlantPort (board thread).
    void measure(double* x) const noexcept override;
    void hold(const double* u) noexcept override;
    void reset_state(const double* x) noexcept override;
    void reset_axis(int axis, double pos, double vel) noexcept override;

private:
    void step_plant() noexcept;
    void publish() noexcept;
    bool is_angle_axis(int a) const noexcept;

    const Plant& plant_;
    BoardConfig board_;
    VirtualConfig cfg_;
    FaultKnobs knobs_;
    FaultCounters fcounts_;
    std::unique_ptr<FaultyCanBus> can_;
    std::unique_ptr<FaultyByteStream> stream_;
    std::unique_ptr<Responder> responder_;

    double x_[kMaxStateDim] = {};      // plant state (angles wrapped, as the plant keeps them)
    double unwrapped_[kMaxAxes] = {};  // encoder positions (multi-turn)
    double u_[kMaxActionDim] = {};
    static constexpr int kDelayRing = kMaxDelayTicks + 1;
    double history_[kDelayRing][kMaxStateDim] = {};
    int delay_ticks_ = 0;
    uint64_t ticks_ = 0;
    uint64_t late_ticks_ = 0;
    mutable rt::Rng rng_;
    rt::Seqlock<BoardSnapshot> snap_;
    std::atomic<bool> stop_flag_{false};
    std::thread thread_;
};

}  // namespace rtdyna::boards
