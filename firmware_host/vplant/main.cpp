// vplant: virtual board firmware. Runs one rig's physics in real time on its own clock and
// answers in that board's protocol on a CAN bus (rig protocol or ODrive: vcan0, SLCAN over a
// tty/pty) or a serial line (Dynamixel 1.0 for the two-link arm), with optional realism and
// fault injection. With --bus loopback it runs in-process against the controller-side driver
// and prints what the driver reads (a self-check of the same code rtdyna embeds).
#include <CLI/CLI.hpp>

#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <memory>
#include <string>
#include <thread>

#include "boards/board_factory.hpp"
#include "boards/virtual/virtual_board.hpp"
#include "boards/virtual/virtual_config.hpp"
#include "firmware_host/common/cli_numbers.hpp"
#include "firmware_host/common/task_registry.hpp"
#include "hal/bus_spec.hpp"
#include "hal/loopback_bus.hpp"
#include "rt/rng.hpp"

using namespace rtdyna;

namespace {

std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop.store(true); }

struct Options {
    std::string board;
    std::string bus;
    std::string protocol;
    std::string config;
    int node = -1;
    // realism
    double encoder_cpr = 0, linear_counts = 0, pos_noise = 0, vel_noise = 0, delay_ms = 0;
    double tick_us = 1000;
    uint64_t seed = 1;
    std::vector<double> initial;
    // faults
    double drop = 0, corrupt = 0;
    double stall_at = -1, stall_for = 1.0;
    double bus_off_at = -1, bus_off_ms = 200;
    double reboot_at = -1;
    double duration = 0;
    double status_every = 1.0;
};

const CLI::Validator kNonNegative = rtdyna::fw::at_least(0);

int64_t mono_ns() {
    return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

void print_status(double t, const boards::BoardSnapshot& s, int dim, int adim) {
    std::printf("vplant: t=%.2fs x=[", t);
    for (int i = 0; i < dim; ++i) std::printf("%s%.4f", i ? ", " : "", s.x[i]);
    std::printf("] u=[");
    for (int j = 0; j < adim; ++j) std::printf("%s%.3f", j ? ", " : "", s.u[j]);
    std::printf("] late=%llu dropped=%llu corrupted=%llu stalled=%llu bus_off=%llu reboots=%llu\n",
                (unsigned long long)s.late_ticks, (unsigned long long)s.faults.dropped,
                (unsigned long long)s.faults.corrupted, (unsigned long long)s.faults.stalled_ticks,
                (unsigned long long)s.faults.bus_off_events, (unsigned long long)s.faults.reboots);
    std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
    CLI::App app{"vplant: a virtual rig board (simulated plant, real-time, on the board's own protocol)"};
    Options o;
    app.add_option("--board", o.board, "pendulum | twolink | cartpole | cartdoublepole")->required()
        ->check(CLI::IsMember({"pendulum", "twolink", "cartpole", "cartdoublepole"}));
    app.add_option("--bus", o.bus,
                   "vcan0 | can0 | socketcan:IF | slcan:/dev/pts/N | slcan:pty | serial:/dev/pts/N | serial:pty | loopback")
        ->required();
    app.add_option("--protocol", o.protocol, "rig | odrive (CAN boards), dynamixel (two-link); default rig / dynamixel")
        ->check(CLI::IsMember({"rig", "odrive", "dynamixel"}));
    app.add_option("--config", o.config, "board TOML file (docs/protocols.md)")->check(CLI::ExistingFile);
    app.add_option("--node", o.node, "rig protocol node id (1..127)")->check(CLI::Range(1, 127));
    app.add_option("--encoder-cpr", o.encoder_cpr, "quantise angles to this many counts per turn (0: off)")->check(kNonNegative);
    app.add_option("--linear-counts", o.linear_counts, "quantise cart positions to counts per m (0: off)")->check(kNonNegative);
    app.add_option("--pos-noise", o.pos_noise, "position noise std dev (rad or m)")->check(kNonNegative);
    app.add_option("--vel-noise", o.vel_noise, "velocity noise std dev (rad/s or m/s)")->check(kNonNegative);
    app.add_option("--delay-ms", o.delay_ms, "transport delay of measurements (ms, whole ticks, <= 255 ticks)")
        ->check(CLI::Range(0.0, boards::kMaxDelayMs));
    app.add_option("--tick-us", o.tick_us, "internal plant step (us)")->check(CLI::Range(boards::kMinTickUs, boards::kMaxTickUs));
    app.add_option("--seed", o.seed, "noise / fault seed");
    app.add_option("--initial", o.initial, "start state, task order (default: the task's start distribution)")->delimiter(',');
    app.add_option("--drop", o.drop, "fraction of transmitted frames / packets lost")->check(CLI::Range(0.0, 1.0));
    app.add_option("--corrupt", o.corrupt, "fraction of transmitted frames / packets corrupted")->check(CLI::Range(0.0, 1.0));
    auto* stall_at = app.add_option("--stall-at", o.stall_at, "stop answering at this time (s)")->check(kNonNegative);
    app.add_option("--stall-for", o.stall_for, "... for this long (s)")->check(kNonNegative)->needs(stall_at);
    auto* bus_off_at = app.add_option("--bus-off-at", o.bus_off_at, "go bus-off at this time (s, CAN boards)")->check(kNonNegative);
    // At most 1000 s: the board keeps the end of the bus-off in int64 nanoseconds.
    app.add_option("--bus-off-ms", o.bus_off_ms, "... for this long (ms)")
        ->check(rtdyna::fw::above(0, 1e6))
        ->needs(bus_off_at);
    app.add_option("--reboot-at", o.reboot_at, "power-cycle the board at this time (s)")->check(kNonNegative);
    app.add_option("--duration", o.duration, "run this long (s); 0: until SIGINT/SIGTERM (loopback: 2 s)")->check(kNonNegative);
    app.add_option("--status-every", o.status_every, "status line period (s); 0: none")->check(kNonNegative);
    try {
        rtdyna::fw::refuse_malformed_numbers(app);
        app.parse(argc, argv);
    } catch (const CLI::CallForHelp& e) {
        return app.exit(e);
    } catch (const CLI::ParseError& e) {
        std::fprintf(stderr, "vplant: %s\n", e.what());
        return 2;
    }

    // Board wiring.
    boards::Protocol proto = o.board == "twolink" ? boards::Protocol::Dynamixel : boards::Protocol::Rig;
    if (!o.protocol.empty()) boards::parse_protocol(o.protocol, proto);
    boards::BoardConfig cfg;
    if (!boards::default_board_config(o.board, proto, cfg)) {
        std::fprintf(stderr, "vplant: the %s board does not speak the %s protocol\n", o.board.c_str(), boards::to_string(proto));
        return 2;
    }
    boards::VirtualConfig vc;
    bool initial_from_file = false;
    if (!o.config.empty()) {
        std::string err = boards::load_board_config(o.config, cfg);
        if (err.empty()) err = boards::load_virtual_config(o.config, vc, cfg.state_dim, &initial_from_file);
        if (!err.empty()) {
            std::fprintf(stderr, "vplant: %s\n", err.c_str());
            return 2;
        }
        if (!o.protocol.empty() && cfg.protocol != proto) {
            std::fprintf(stderr, "vplant: --protocol %s contradicts protocol = \"%s\" in %s\n", o.protocol.c_str(),
                         boards::to_string(cfg.protocol), o.config.c_str());
            return 2;
        }
        proto = cfg.protocol;
    }
    if (o.node >= 0 && proto != boards::Protocol::Rig) {
        std::fprintf(stderr, "vplant: --node is the rig protocol's node id; the %s protocol has none (a board TOML file sets its ids)\n",
                     boards::to_string(proto));
        return 2;
    }
    if (o.bus_off_at >= 0 && proto == boards::Protocol::Dynamixel) {
        std::fprintf(stderr, "vplant: --bus-off-at is a CAN fault; the dynamixel protocol runs on a serial line\n");
        return 2;
    }
    if (o.node >= 0) cfg.node = static_cast<uint8_t>(o.node);
    if (app.count("--encoder-cpr")) vc.encoder_cpr = o.encoder_cpr;
    if (app.count("--linear-counts")) vc.linear_counts_per_m = o.linear_counts;
    if (app.count("--pos-noise")) vc.pos_noise = o.pos_noise;
    if (app.count("--vel-noise")) vc.vel_noise = o.vel_noise;
    if (app.count("--delay-ms")) vc.delay_ns = static_cast<int64_t>(o.delay_ms * 1e6);
    if (app.count("--tick-us")) vc.tick_ns = static_cast<int64_t>(o.tick_us * 1e3);
    if (app.count("--seed")) vc.seed = o.seed;
    // The delay counts in ticks of the board: the [virtual] table's rule, on the values the
    // board gets (the flags over the file's).
    if (const std::string why = boards::delay_problem(vc.delay_ns, vc.tick_ns); !why.empty()) {
        std::fprintf(stderr, "vplant: --delay-ms / --tick-us: %s\n", why.c_str());
        return 2;
    }
    const fw::TaskEntry* task = fw::find_task(o.board);
    if (!task) {
        std::fprintf(stderr, "vplant: no task named %s\n", o.board.c_str());
        return 2;
    }
    if (!o.initial.empty()) {
        if (static_cast<int>(o.initial.size()) != cfg.state_dim) {
            std::fprintf(stderr, "vplant: --initial needs %d numbers for %s, got %zu\n", cfg.state_dim, o.board.c_str(), o.initial.size());
            return 2;
        }
        for (int i = 0; i < cfg.state_dim; ++i) vc.initial[i] = o.initial[i];
    } else if (!initial_from_file) {
        rt::Rng rng(vc.seed);
        const boards::TaskState s0 = task->task->start(rng);
        for (int i = 0; i < cfg.state_dim; ++i) vc.initial[i] = s0[i];
    }
    if (const std::string v = boards::validate(cfg); !v.empty()) {
        std::fprintf(stderr, "vplant: %s\n", v.c_str());
        return 2;
    }

    // The medium. A --bus that does not parse, or that does not open, is a usage error.
    const bool serial = o.bus.rfind("serial:", 0) == 0;
    hal::CanSpec can_spec;
    hal::SerialSpec serial_spec;
    if (const hal::Error e = serial ? hal::parse_serial_spec(o.bus, serial_spec) : hal::parse_can_spec(o.bus, can_spec);
        e.code != hal::ErrorCode::None) {
        std::fprintf(stderr, "vplant: --bus: %s\n", e.message.c_str());
        return 2;
    }
    const bool loopback = !serial && can_spec.kind == hal::CanSpec::Kind::Loopback;
    if (serial != (proto == boards::Protocol::Dynamixel) && !loopback) {
        std::fprintf(stderr, "vplant: the %s protocol does not run on %s (%s)\n", boards::to_string(proto), o.bus.c_str(),
                     serial ? "use a CAN bus: vcan0, slcan:..." : "use serial:/dev/... or serial:pty");
        return 2;
    }
    if (loopback && proto == boards::Protocol::Dynamixel) {
        std::fprintf(stderr, "vplant: the Dynamixel arm needs a serial line; use --bus serial:pty\n");
        return 2;
    }
    hal::LoopbackBus lbus;
    std::unique_ptr<hal::CanBus> can, ctl_can;
    std::unique_ptr<hal::ByteStream> line;
    hal::OpenInfo info;
    boards::VirtualBoard board(*task->plant, cfg, vc);
    std::string attach_err;
    if (loopback) {
        auto b = hal::open_can("loopback:vplant", &lbus, &info);
        auto c = hal::open_can("loopback:controller", &lbus, nullptr);
        if (!b.ok() || !c.ok()) {
            std::fprintf(stderr, "vplant: %s\n", (!b.ok() ? b.message() : c.message()).c_str());
            return 1;
        }
        can = b.release();
        ctl_can = c.release();
        attach_err = board.attach_can(*can);
    } else if (serial) {
        auto s = hal::open_stream(o.bus, &info);
        if (!s.ok()) {
            std::fprintf(stderr, "vplant: --bus: %s\n", s.message().c_str());
            return 2;
        }
        line = s.release();
        attach_err = board.attach_stream(*line);
    } else {
        // On a serial line vplant is the SLCAN adapter (the controller is the host).
        if (can_spec.kind == hal::CanSpec::Kind::Slcan) can_spec.adapter = true;
        auto c = hal::open_can(can_spec, nullptr, &info);
        if (!c.ok()) {
            std::fprintf(stderr, "vplant: --bus: %s\n", c.message().c_str());
            return 2;
        }
        can = c.release();
        attach_err = board.attach_can(*can);
    }
    if (!attach_err.empty()) {
        std::fprintf(stderr, "vplant: %s\n", attach_err.c_str());
        return 2;
    }
    std::printf("vplant: %s board, %s protocol on %s", o.board.c_str(), boards::to_string(proto),
                info.description.empty() ? o.bus.c_str() : info.description.c_str());
    if (!info.pty_slave_path.empty())
        std::printf(" -- controller: --bus %s:%s", serial ? "serial" : "slcan", info.pty_slave_path.c_str());
    std::printf("\n");
    std::fflush(stdout);

    std::signal(SIGINT, on_signal);
    std::signal(SIGTERM, on_signal);
    boards::FaultKnobs& k = board.knobs();
    k.drop_fraction.store(o.drop);
    k.corrupt_fraction.store(o.corrupt);

    // Loopback self-check: the controller-side driver of the same protocol, in this process.
    std::unique_ptr<boards::BoardDriver> drv;
    if (loopback) {
        boards::DriverResult r = boards::make_driver(cfg, ctl_can.get(), nullptr);
        if (!r.driver) {
            std::fprintf(stderr, "vplant: %s\n", r.error.c_str());
            return 1;
        }
        drv = std::move(r.driver);
        if (o.duration == 0) o.duration = 2.0;
    }

    board.start();
    const int64_t t0 = mono_ns();
    double next_status = o.status_every;
    bool stalled = false, bus_off_done = false, reboot_done = false;
    int64_t last_enable = -1;
    while (!g_stop.load()) {
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
        const double t = (mono_ns() - t0) * 1e-9;
        if (o.stall_at >= 0) {
            const bool want = t >= o.stall_at && t < o.stall_at + o.stall_for;
            if (want != stalled) { k.stall.store(want); stalled = want; }
        }
        if (o.bus_off_at >= 0 && !bus_off_done && t >= o.bus_off_at) {
            k.bus_off_ns.store(static_cast<int64_t>(o.bus_off_ms * 1e6));
            bus_off_done = true;
        }
        if (o.reboot_at >= 0 && !reboot_done && t >= o.reboot_at) {
            k.reboot_requests.fetch_add(1);
            reboot_done = true;
        }
        if (drv) {
            drv->poll(mono_ns() - t0);
            // Keep it enabled (again after faults), zero torque: the plant moves on its own.
            const boards::Faults f = drv->faults();
            if ((f.has(boards::kFaultNotEnabled) || f.has(boards::kFaultRebooted)) &&
                (last_enable < 0 || mono_ns() - last_enable > 300'000'000)) {
                drv->enable();
                last_enable = mono_ns();
            }
            const double zero[boards::kMaxActionDim] = {};
            drv->command(zero);
        }
        if (o.status_every > 0 && t >= next_status) {
            next_status += o.status_every;
            print_status(t, board.snapshot(), cfg.state_dim, cfg.action_dim);
            if (drv) {
                boards::BoardState st;
                const bool fresh = drv->latest(st);
                char fb[160];
                boards::describe(drv->faults(), fb, sizeof fb);
                const boards::DriverCounters& c = drv->counters();
                std::printf("vplant: driver %s x=[", drv->name());
                for (int i = 0; i < st.dim; ++i) std::printf("%s%.4f", i ? ", " : "", st.x[i]);
                std::printf("] fresh=%d faults=%s rx=%llu decode_errors=%llu seq_gaps=%llu\n", fresh ? 1 : 0, fb,
                            (unsigned long long)c.frames_rx, (unsigned long long)c.decode_error_total(),
                            (unsigned long long)c.seq_gaps);
                std::fflush(stdout);
            }
        }
        if (o.duration > 0 && t >= o.duration) break;
    }
    board.stop();
    if (drv) drv->zero();
    const boards::BoardSnapshot s = board.snapshot();
    print_status((mono_ns() - t0) * 1e-9, s, cfg.state_dim, cfg.action_dim);
    std::printf("vplant: %llu ticks, %llu late\n", (unsigned long long)s.ticks, (unsigned long long)s.late_ticks);
    return 0;
}
