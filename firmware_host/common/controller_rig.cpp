#include "firmware_host/common/controller_rig.hpp"

#include "boards/dynamixel/driver.hpp"
#include "boards/odrive/driver.hpp"
#include "boards/rigproto/driver.hpp"
#include "hal/bus_spec.hpp"

#include <pthread.h>
#include <sched.h>

namespace rtdyna::fw {

Rig::~Rig() {
    stop_vboard();
    driver.reset();
    vboard.reset();
}

void Rig::start_vboard(int prio) {
    if (!vboard || vboard_thread.joinable()) return;
    vboard_stop.store(false);
    vboard_thread = std::thread([this] { vboard->run(vboard_stop); });
    if (prio > 0) {
        sched_param sp{};
        sp.sched_priority = prio;
        vboard_fifo = pthread_setschedparam(vboard_thread.native_handle(), SCHED_FIFO, &sp) == 0;
    }
}

void Rig::stop_vboard() {
    vboard_stop.store(true);
    if (vboard_thread.joinable()) vboard_thread.join();
}

namespace {
// The virtual board of the task's plant, at the task's start state (not yet attached).
void make_vboard(const Config& cfg, const TaskEntry& task, const RigOptions& opt, Rig& rig) {
    boards::VirtualConfig vc;
    vc.tick_ns = opt.vboard_tick_ns;
    vc.seed = cfg.run.seed + 7;
    rt::Rng rng(cfg.run.seed);
    const learner::StateVec s0 = task.env->start(rng);
    for (int i = 0; i < boards::kMaxStateDim; ++i) vc.initial[i] = s0[static_cast<std::size_t>(i)];
    rig.vboard = std::make_unique<boards::VirtualBoard>(*task.plant, rig.board, vc);
}
}  // namespace

std::string resolve_board_config(const Config& cfg, const RigOptions& opt, boards::BoardConfig& board) {
    const bool serial = cfg.run.bus.rfind("serial:", 0) == 0;
    const boards::Protocol proto = serial ? boards::Protocol::Dynamixel : boards::Protocol::Rig;
    // A CAN rig whose boards do not speak the rig protocol may still be ODrive-driven.
    if (!boards::default_board_config(cfg.run.board, proto, board) &&
        (serial || !boards::default_board_config(cfg.run.board, boards::Protocol::Odrive, board)))
        return "board '" + cfg.run.board + "' has no " + boards::to_string(proto) + " configuration" +
               (serial ? "" : " (a serial:... bus for its Dynamixel servos?)");
    if (!opt.board_config.empty()) {
        const std::string e = boards::load_board_config(opt.board_config, board);
        if (!e.empty()) return e;
    }
    board.node = static_cast<uint8_t>(cfg.run.node_id);
    if (opt.state_period_ns > 0) board.state_period_ns = opt.state_period_ns;
    return boards::validate(board);
}

std::string open_rig(const Config& cfg, const TaskEntry& task, const RigOptions& opt,
                     const boards::BoardConfig& board, Rig& rig) {
    const std::string& spec = cfg.run.bus;
    const bool serial = spec.rfind("serial:", 0) == 0;
    rig.board = board;
    const boards::Protocol proto = rig.board.protocol;

    // --virtual-board on a pty (validate() refuses it elsewhere): the board runs in this process
    // on the pty's other side (as the SLCAN adapter, or as the Dynamixel servos): the serial path
    // end to end, one program.
    const bool virtual_on_pty = bus_takes_virtual_board(spec) && cfg.run.virtual_board;
    if (serial) {
        if (proto != boards::Protocol::Dynamixel) return "a serial bus needs the dynamixel protocol";
        hal::OpenInfo info;
        std::string host_spec = spec;
        if (virtual_on_pty) {
            // The servos' side is the pty master (as vplant holds it), the controller opens the
            // slave like a USB-serial adapter: the same SerialPort code as on the rig.
            auto b = hal::open_stream("serial:pty", &info);
            if (!b) return b.message();
            rig.board_stream = b.release();
            host_spec = "serial:" + info.pty_slave_path;
        }
        auto s = hal::open_stream(host_spec, &info);
        if (!s) return "--bus / run.bus: " + s.message();  // the user's bus: name where it came from
        rig.stream = s.release();
        rig.driver = std::make_unique<boards::dynamixel::Driver>(*rig.stream, rig.board);
        rig.description = info.description;
        if (virtual_on_pty) {
            make_vboard(cfg, task, opt, rig);
            if (const std::string e = rig.vboard->attach_stream(*rig.board_stream); !e.empty()) return e;
            if (opt.start_vboard) rig.start_vboard(opt.vboard_prio);
            rig.description += " with a virtual " + cfg.run.board + " board (dynamixel protocol) on the pty's master";
        }
        return "";
    }
    if (proto == boards::Protocol::Dynamixel) return "the dynamixel protocol needs a serial bus (serial:/dev/...)";

    const bool loopback = spec == "loopback" || spec.rfind("loopback:", 0) == 0;
    if (loopback) rig.loopback = std::make_unique<hal::LoopbackBus>();
    // A virtual board on an SLCAN pty: the board is the adapter on the pty's master side (as
    // vplant is), the controller the host on its slave side.
    std::string host_spec = spec;
    std::string pty_path;
    if (virtual_on_pty) {
        hal::OpenInfo binfo;
        auto b = hal::open_can("slcan:pty,adapter", nullptr, &binfo);
        if (!b) return b.message();
        rig.board_can = b.release();
        pty_path = binfo.pty_slave_path;
        host_spec = "slcan:" + pty_path + ",nowait";
    }
    hal::OpenInfo info;
    auto bus = hal::open_can(host_spec, rig.loopback.get(), &info);
    if (!bus) return "--bus / run.bus: " + bus.message();
    rig.can = bus.release();
    rig.description = info.description.empty() ? spec : info.description;

    if (proto == boards::Protocol::Odrive) {
        auto d = std::make_unique<boards::odrive::Driver>(*rig.can, rig.board);
        if (!d->install_filters()) return "cannot install the ODrive receive filters on " + spec;
        rig.driver = std::move(d);
    } else {
        auto d = std::make_unique<boards::rigproto::Driver>(*rig.can, rig.board);
        if (!d->install_filters()) return "cannot install the rig protocol receive filters on " + spec;
        rig.driver = std::move(d);
    }

    hal::CanBus* board_side = nullptr;
    if (loopback) {
        auto ep = rig.loopback->connect("virtual-board");
        if (!ep) return ep.message();
        rig.board_end = ep.release();
        board_side = rig.board_end.get();
    } else if (rig.board_can) {
        board_side = rig.board_can.get();
    }
    if (board_side) {
        make_vboard(cfg, task, opt, rig);
        if (const std::string e = rig.vboard->attach_can(*board_side); !e.empty()) return e;
        if (opt.start_vboard) rig.start_vboard(opt.vboard_prio);
        rig.description = (loopback ? std::string("in-process loopback bus") : "SLCAN over the pty " + pty_path) +
                          " with a virtual " + cfg.run.board + " board (" + boards::to_string(proto) + " protocol)";
    }
    return "";
}

}  // namespace rtdyna::fw
