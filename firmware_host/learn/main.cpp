// learn: accelerated learning experiments on the simulated plants (Section VI), and rollouts
// that print the plants' trajectories for checking our physics against the paper's.
#include <CLI/CLI.hpp>

#include <algorithm>
#include <cstdio>
#include <iterator>
#include <sstream>
#include <string>

#include "firmware_host/common/cli_numbers.hpp"
#include "firmware_host/common/output_file.hpp"
#include "firmware_host/learn/algo_registry.hpp"
#include "firmware_host/learn/commands.hpp"

using namespace rtdyna::fw::learn;

namespace {

// `learn run`'s options that differ between the runs of one sweep cell (the last, the file itself).
constexpr const char* kPerRun[] = {"runs", "first-run", "seed", "json", "csv", "jobs", "quiet",
                                   "progress-every", "calibration-file"};

// "--runs, --first-run, ... and --progress-every", for --calibration-file's help.
std::string per_run_flags() {
    constexpr std::size_t n = std::size(kPerRun) - 1;
    std::string out;
    for (std::size_t i = 0; i < n; ++i)
        out += std::string(i == 0 ? "" : i + 1 == n ? " and " : ", ") + "--" + kPerRun[i];
    return out;
}

// The options given to `learn run` but the per-run ones, as one line: the configuration a
// --calibration-file's Ks belong to.
std::string run_identity(const CLI::App& run) {
    std::istringstream in(run.config_to_str(false, false));
    std::string line, out;
    while (std::getline(in, line)) {
        const std::string key = line.substr(0, line.find('='));
        if (line.empty() || std::find(std::begin(kPerRun), std::end(kPerRun), key) != std::end(kPerRun)) continue;
        out += (out.empty() ? "" : " ") + line;
    }
    return out;
}

}  // namespace

int main(int argc, char** argv) {
    CLI::App app{"learn: accelerated-time learning experiments on the paper's simulated tasks"};
    app.require_subcommand(1);

    RunOptions ro;
    CLI::App* run = app.add_subcommand("run", "learn from scratch --runs times; print rise time and end performance");
    run->add_option("--task", ro.tasks, "task name(s), comma-separated, or 'all' (see `learn list`)")->required();
    std::string algo_names;
    for (const AlgoInfo* a : all_algos()) algo_names += (algo_names.empty() ? "" : ", ") + a->name;
    run->add_option("--algo", ro.algo, "algorithm: " + algo_names)->capture_default_str();
    run->add_option("--runs", ro.runs, "independent runs per task (>= 1)")->capture_default_str();
    run->add_option("--seed", ro.seed, "base seed; run i uses a seed derived from (seed, i)")->capture_default_str();
    run->add_option("--first-run", ro.first_run,
                    "number of the first run: a batch of --runs from here has the seeds those runs have in "
                    "a batch from 1 (to split a table's row, or repeat one of its runs)")
        ->capture_default_str();
    run->add_option("--max-time", ro.max_time_s, "simulated learning seconds per run (default: per task)");
    run->add_option("--threshold", ro.threshold, "rise-time threshold (default: per task, docs/RESULTS.md)");
    run->add_option("--csv", ro.csv, "write learning curves: task,algo,run,sim_time_s,test_return")
        ->check(rtdyna::fw::output_file_problem);
    run->add_option("--json", ro.json, "write the final table as JSON")->check(rtdyna::fw::output_file_problem);
    run->add_option("--jobs", ro.jobs, "runs in parallel (one thread each)")->capture_default_str();
    run->add_option("--table-bits", ro.table_bits, "weight table size 2^bits (10..30)")->capture_default_str();
    run->add_option("--alpha", ro.alpha, "override Table I's alpha");
    run->add_option("--gamma", ro.gamma, "override Table I's gamma");
    run->add_option("--lambda", ro.lambda, "override Table I's lambda");
    run->add_option("--epsilon", ro.epsilon, "override Table I's epsilon");
    run->add_option("--q-init", ro.q_init, "override the task's initial Q(s,a) (a constant; docs/plants.md)");
    run->add_flag("--quiet", ro.quiet, "no progress lines");
    run->add_option("--progress-every", ro.progress_every_s,
                    "within a run, a progress line (stderr) at most every this many seconds of wall time, "
                    "at a test trial's end (0: every test trial)")
        ->capture_default_str();
    run->add_option("--calibration-file", ro.calibration_file,
                    "--realtime-equivalent: keep the measured K in FILE (and a lock in FILE.lock) for later runs "
                    "of the same options, other processes too; the first run measures, the others read it (a "
                    "sweep cell's runs share one K). A FILE of other options is refused. Every option but " +
                        per_run_flags() + " must match")
        ->type_name("FILE");
    for (const AlgoInfo* a : all_algos())
        if (a->add_options) a->add_options(*run);

    RolloutOptions rl;
    CLI::App* rollout = app.add_subcommand(
        "rollout", "apply action indices from a state; print t,s1..sn,reward,terminal per control step");
    rollout->add_option("--task", rl.task, "task name")->required();
    rollout->add_option("--state", rl.state, "start state v1,v2,... (the task's order and units)")->required();
    rollout->add_option("--actions", rl.actions, "action indices i1,i2,... (two-link: 3*i1+i2)")->required();

    HashStatsOptions hs;
    CLI::App* hash = app.add_subcommand("hashstats", "measure hash collisions of the tile coding on a SARSA run");
    hash->add_option("--task", hs.task, "task name")->required();
    hash->add_option("--max-time", hs.max_time_s, "simulated learning seconds")->capture_default_str();
    hash->add_option("--table-bits", hs.table_bits, "weight table size 2^bits")->capture_default_str();
    hash->add_option("--seed", hs.seed, "seed")->capture_default_str();

    ModelErrorOptions me;
    CLI::App* merr = app.add_subcommand(
        "model-error", "how far the LWR model's predictions are from the true plant (state, reward, open-loop return)");
    merr->add_option("--task", me.task, "task name")->required();
    merr->add_option("--data", me.data, "model data: sarsa (a SARSA(lambda) run's first transitions) or random")
        ->capture_default_str();
    merr->add_option("--model-size", me.model_size, "transitions in the model")->capture_default_str();
    merr->add_option("--horizon", me.horizon, "open-loop rollout steps")->capture_default_str();
    merr->add_option("--queries", me.queries, "one-step comparisons")->capture_default_str();
    merr->add_option("--knn-eps", me.eps, "approximate kNN epsilon (0 = exact)")->capture_default_str();
    merr->add_option("--knn-distance", me.knn_distance, "neighbour distance on angles: periodic or plain")
        ->capture_default_str();
    merr->add_option("--reward-fit", me.reward_fit, "LWR fit of the reward: linear (Eq. 17) or quadratic")
        ->capture_default_str();
    merr->add_option("--seed", me.seed, "seed")->capture_default_str();

    StartsOptions so;
    CLI::App* starts = app.add_subcommand(
        "starts", "a run's trial start states as CSV (learning and test alternately, as learn run draws them), "
                  "each test start with its distance to the nearest earlier learning start");
    starts->add_option("--task", so.task, "task name")->required();
    starts->add_option("--seed", so.seed, "base seed, as learn run's")->capture_default_str();
    starts->add_option("--first-run", so.first_run, "number of the first run, as learn run's")->capture_default_str();
    starts->add_option("--runs", so.runs, "runs")->capture_default_str();
    starts->add_option("--trials", so.trials, "learning trials per run (each followed by its test trial)")
        ->capture_default_str();

    CLI::App* list = app.add_subcommand("list", "list tasks and algorithms");

    try {
        rtdyna::fw::refuse_malformed_numbers(app);
        app.parse(argc, argv);
    } catch (const CLI::CallForHelp& e) {
        return app.exit(e);
    } catch (const CLI::CallForAllHelp& e) {
        return app.exit(e);
    } catch (const CLI::CallForVersion& e) {
        return app.exit(e);
    } catch (const CLI::ParseError& e) {
        // A mistyped subcommand reaches CLI11 as "no subcommand": name the word and the choices.
        if (app.get_subcommands().empty() && argc > 1 && argv[1][0] != '-') {
            std::string names;
            for (const CLI::App* sub : app.get_subcommands({})) names += (names.empty() ? "" : ", ") + sub->get_name();
            std::fprintf(stderr, "learn: unknown subcommand '%s' (subcommands: %s)\n", argv[1], names.c_str());
        } else {
            std::fprintf(stderr, "learn: %s\n", e.what());
        }
        return 2;
    }
    if (run->parsed()) {
        if (const std::string e = foreign_option(*run, ro.algo); !e.empty()) {
            std::fprintf(stderr, "learn run: %s\n", e.c_str());
            return 2;
        }
        ro.identity = run_identity(*run);
        return run_command(ro);
    }
    if (rollout->parsed()) return rollout_command(rl);
    if (list->parsed()) return list_command();
    if (hash->parsed()) return hashstats_command(hs);
    if (merr->parsed()) return model_error_command(me);
    if (starts->parsed()) return starts_command(so);
    return 2;
}
