#pragma once
// `learn bench-planning`: planning updates per second on a fixed LWR model of a given size, the
// split of one update's time (kNN search, regression, Q update), and the scaling with threads.
// Registered as a subcommand by algo_dyna.cpp (through the `run` subcommand's parent), so that
// the learn program's main.cpp needs no change.
#include <cstdint>
#include <string>

namespace rtdyna::fw::learn {

struct BenchPlanningOptions {
    std::string task = "pendulum";
    long model_size = 10000;   // transitions in the model
    int threads = 1;           // planning threads for the throughput figure
    double seconds = 2.0;      // throughput measurement per figure
    long steps = 0;            // > 0: only run this many planning steps on one thread (callgrind)
    double eps = 0.5;          // approximate kNN search
    long leaf_size = 12;       // kd-tree leaf size
    std::string knn_distance = "periodic";  // periodic | plain (LwrConfig::periodic_distance)
    std::string reward_fit = "linear";      // linear | quadratic (LwrConfig::reward_fit)
    std::string knn_search = "automatic";   // automatic | scan | walk (LwrConfig::search)
    uint64_t seed = 1;
    std::string json;
};

int bench_planning_command(const BenchPlanningOptions& o);

}  // namespace rtdyna::fw::learn

namespace rtdyna::learner {
class Model;
struct Problem;
class Environment;
}  // namespace rtdyna::learner

namespace rtdyna::fw::learn {
// Fills a model with n transitions of random-action episodes (half from the task's start
// distribution, half from uniform states within its ranges) and publishes it.
void fill_random_model(learner::Model& m, const learner::Problem& p, const learner::Environment& env, long n,
                       uint64_t seed);

}  // namespace rtdyna::fw::learn
