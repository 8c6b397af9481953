// rtdyna: learns a motor rig on-line, in real time, with parallel DYNA (see docs/rtdyna.md).
//   rtdyna --board pendulum --bus loopback --duration-s 60 --log-dir build/run
//   rtdyna report build/run
//   rtdyna plan-bench build/run/checkpoint.bin 10 1     (planning throughput without the loop)
#include <cstdio>

#include "firmware_host/common/controller.hpp"
#include "firmware_host/common/controller_signals.hpp"
#include "firmware_host/common/report.hpp"
#include "firmware_host/common/run_config_cli.hpp"

#include <cstring>

int plan_bench(int argc, char** argv);  // plan_bench.cpp

int main(int argc, char** argv) {
    using namespace rtdyna::fw;
    if (argc > 1 && std::strcmp(argv[1], "plan-bench") == 0) return plan_bench(argc, argv);
    const CliResult cli = parse_command_line(argc, argv);
    switch (cli.mode) {
        case CliResult::Mode::Exit:
            std::fputs(cli.output.c_str(), cli.exit_code == 0 ? stdout : stderr);
            std::fputc('\n', cli.exit_code == 0 ? stdout : stderr);
            return cli.exit_code;
        case CliResult::Mode::Report: {
            const ReportResult r = make_report(cli.report_dir);
            std::fprintf(r.ok ? stdout : stderr, "%s\n", r.message.c_str());
            return r.ok ? 0 : r.not_a_log_folder ? 2 : 1;
        }
        case CliResult::Mode::Run: break;
    }
    // Before any other thread exists: SIGINT/SIGTERM go to the signal thread only.
    StopSignals& sig = StopSignals::install();
    ControllerHooks hooks;
    hooks.stop = &sig.stop_flag();
    hooks.zeroed = sig.zeroed_flag();
    return run_controller(cli.cfg, hooks);
}
