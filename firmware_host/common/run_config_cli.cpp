// The flags layer: CLI11 parses into temporaries; a flag that was given (count() > 0) overrides
// what the TOML files said, so "flags override the file" holds for every key with a flag.
#include "firmware_host/common/run_config_cli.hpp"

#include <algorithm>
#include <cstdlib>
#include <optional>

#include <CLI/CLI.hpp>

#include "firmware_host/common/cli_numbers.hpp"

namespace rtdyna::fw {

namespace {

template <typename T>
void take_if(const CLI::Option* o, const T& v, T& dst) {
    if (o->count() > 0) dst = v;
}

}  // namespace

CliResult parse_command_line(int argc, const char* const* argv) {
    CliResult res;
    CLI::App app{"rtdyna: learns a motor rig on-line in real time with parallel DYNA (SARSA(lambda) + LWR model)",
                 "rtdyna"};
    app.set_help_flag("-h,--help", "Print this help and exit");

    std::vector<std::string> configs;
    std::string board, bus, algo, log_dir, resume, summary_json, on_fault;
    int table_bits = 0;
    std::string board_config;
    int planners = 0, cpu = 0, prio = 0, tick_us = 0, test_every = 0, node_id = 0, stale = 0;
    double duration_s = 0, checkpoint_every_s = 0, rise = 0, control_step_s = 0;
    uint64_t seed = 0;
    bool best_effort = false;

    auto* o_config = app.add_option("--config", configs, "TOML file(s) with [run] [limits] [watchdog] [reset] [learner]; "
                                                          "later files and flags override earlier")
                         ->check(CLI::ExistingFile);
    (void)o_config;
    auto* o_board = app.add_option("--board", board, "pendulum | twolink | cartpole | cartdoublepole (default pendulum)");
    auto* o_bus = app.add_option("--bus", bus, "loopback | vcan0 | slcan:/dev/ttyACM0 | serial:/dev/ttyUSB0 (default loopback)");
    auto* o_algo = app.add_option("--algo", algo, "dyna | sarsa | llfqi (default dyna; llfqi checkpoints its samples and their targets)")
                       ->check(CLI::IsMember({"dyna", "sarsa", "llfqi"}));
    const std::string planner_limits = "dyna: 0 to " + std::to_string(kMaxDynaPlanners) + ", llfqi: " +
                                       std::to_string(kMinLlfqiEvaluators) + " to " + std::to_string(kMaxLlfqiEvaluators);
    auto* o_planners = app.add_option("--planners", planners, "planning threads, llfqi: evaluators (" + planner_limits +
                                                                  "; default: every core but the control core)")
                           ->check(CLI::Range(0, std::max(kMaxDynaPlanners, kMaxLlfqiEvaluators)));
    auto* o_cpu = app.add_option("--cpu", cpu, "core of the control thread (default: the last core)")->check(CLI::Range(0, 4095));
    auto* o_prio = app.add_option("--prio", prio, "SCHED_FIFO priority of the control thread (default 80)")->check(CLI::Range(1, 99));
    auto* o_dur = app.add_option("--duration-s", duration_s, "run time in seconds, 0 = until SIGINT (default 60)")
                      ->check(CLI::Range(0.0, 1e9));
    auto* o_tick = app.add_option("--tick-us", tick_us, "base tick for I/O and safety, 0 or at least " + std::to_string(kMinTickUs) +
                                                         "; acts every n-th tick (default: control step)")
                       ->check(CLI::Range(0, 10'000'000))
                       ->check(CLI::Validator([](std::string& v) { return tick_us_problem(std::strtoll(v.c_str(), nullptr, 10)); }, ""));
    auto* o_log = app.add_option("--log-dir", log_dir, "folder for CSV logs, checkpoints, plots (default rtdyna-log)");
    auto* o_resume = app.add_option("--resume", resume, "continue learning from this checkpoint (llfqi only from an llfqi one, dyna/sarsa from dyna/sarsa)")->check(CLI::ExistingFile);
    auto* o_json = app.add_option("--summary-json", summary_json, "also write the summary as JSON to this file")
                       ->check(CLI::Validator([](std::string& v) { return v.empty() ? std::string("empty file name") : std::string(); }, ""));
    auto* o_seed = app.add_option("--seed", seed, "random seed (default 1)");
    auto* o_be = app.add_flag("--best-effort", best_effort, "run without SCHED_FIFO/mlockall if not permitted; figures are marked");
    bool virtual_board = false;
    auto* o_vb = app.add_flag("--virtual-board", virtual_board,
                              "with --bus slcan:pty or serial:pty: a virtual board of the plant in this process on the pty's other side");
    auto* o_ck = app.add_option("--checkpoint-every-s", checkpoint_every_s, "checkpoint period, 0 = only at exit (default 10)")
                     ->check(CLI::Range(0.0, 1e9));
    auto* o_test = app.add_option("--test-every", test_every, "one test trial after every N learning trials (default 1)")
                       ->check(CLI::Range(1, 1'000'000));
    auto* o_rise = app.add_option("--rise-threshold", rise, "test return counted as 'risen' (default: the task's)");
    auto* o_node = app.add_option("--node-id", node_id, "the board's node id on the bus (default 1)")->check(CLI::Range(0, 63));
    auto* o_step = app.add_option("--control-step-s", control_step_s, "control step (default: the task's, 0.03 s pendulum)")
                       ->check(CLI::Range(0.001, 10.0));
    auto* o_fault = app.add_option("--on-fault", on_fault, "after a watchdog fault: wait (for recovery) | exit (default wait)")
                        ->check(CLI::IsMember({"wait", "exit"}));
    auto* o_stale = app.add_option("--stale-cycles", stale, "cycles without a fresh state before the watchdog trips (default 3)")
                        ->check(CLI::Range(1, 1000));

    auto* o_bits = app.add_option("--table-bits", table_bits, "weight table of 2^bits floats (default 22)")
                       ->check(CLI::Range(10, 28));
    auto* o_bcfg = app.add_option("--board-config", board_config, "boards/ TOML file: protocol, node ids, scaling, timing")
                       ->check(CLI::ExistingFile);

    std::string report_dir;
    CLI::App* report = app.add_subcommand("report", "turn a log folder into PNG plots (learning curve, latency histogram)");
    report->add_option("DIR", report_dir, "log folder of a run")->required()->check(CLI::ExistingDirectory);

    try {
        rtdyna::fw::refuse_malformed_numbers(app);
        app.parse(argc, argv);
    } catch (const CLI::CallForHelp&) {
        res.mode = CliResult::Mode::Exit;
        res.exit_code = 0;
        res.output = app.help();
        return res;
    } catch (const CLI::ParseError& e) {
        res.mode = CliResult::Mode::Exit;
        res.exit_code = 2;
        std::string what = e.what();
        while (!what.empty() && (what.back() == '\n' || what.back() == '\r')) what.pop_back();
        for (auto& c : what)
            if (c == '\n') c = ' ';
        res.output = "rtdyna: error: " + what + " (see --help)";
        return res;
    }

    if (report->parsed()) {
        res.mode = CliResult::Mode::Report;
        res.report_dir = report_dir;
        return res;
    }

    Config cfg;
    const auto fail = [&](const ConfigError& e) {
        res.mode = CliResult::Mode::Exit;
        res.exit_code = 2;
        res.output = std::string("rtdyna: error: ") + to_string(e.kind) + ": " + e.message;
        return res;
    };
    std::optional<std::string> board_flag;
    if (o_board->count() > 0) board_flag = board;
    if (auto e = load_config(cfg, configs, board_flag)) return fail(*e);

    take_if(o_bus, bus, cfg.run.bus);
    if (o_algo->count() > 0) cfg.run.algo = *parse_algo(algo);
    take_if(o_planners, planners, cfg.run.planners);
    take_if(o_cpu, cpu, cfg.run.cpu);
    take_if(o_prio, prio, cfg.run.prio);
    take_if(o_dur, duration_s, cfg.run.duration_s);
    take_if(o_tick, tick_us, cfg.run.tick_us);
    take_if(o_log, log_dir, cfg.run.log_dir);
    take_if(o_resume, resume, cfg.run.resume);
    take_if(o_json, summary_json, cfg.run.summary_json);
    take_if(o_seed, seed, cfg.run.seed);
    if (o_be->count() > 0) cfg.run.best_effort = true;
    if (o_vb->count() > 0) cfg.run.virtual_board = true;
    take_if(o_ck, checkpoint_every_s, cfg.run.checkpoint_every_s);
    take_if(o_test, test_every, cfg.run.test_every);
    take_if(o_rise, rise, cfg.run.rise_threshold);
    take_if(o_node, node_id, cfg.run.node_id);
    take_if(o_step, control_step_s, cfg.run.control_step_s);
    if (o_fault->count() > 0) cfg.watchdog.on_fault = on_fault == "wait" ? OnFault::Wait : OnFault::Exit;
    take_if(o_stale, stale, cfg.watchdog.stale_cycles);
    take_if(o_bits, table_bits, cfg.run.table_bits);
    take_if(o_bcfg, board_config, cfg.run.board_config);

    if (auto e = validate(cfg)) return fail(*e);
    res.mode = CliResult::Mode::Run;
    res.cfg = std::move(cfg);
    return res;
}

}  // namespace rtdyna::fw
