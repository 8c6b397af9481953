#pragma once
// A sweep's result files as `learn run --runs 1 --json --csv` writes them into the layout of
// `learn plan` (DIR/<row>/<task>/seed-<S>.json and .csv), for the tests of `learn plan` and
// `learn report`.
#include <stdlib.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <utility>
#include <vector>

namespace rtdyna::testing {

inline std::string make_tmp() {
    char tmpl[] = "/tmp/learn_plan_test.XXXXXX";
    const char* d = mkdtemp(tmpl);
    return d ? d : "";
}

// A finished run.
inline void write_run(const std::string& dir, const std::string& row, const std::string& task, int seed,
                      const std::vector<std::pair<double, double>>& curve, double wall_s = 1.5) {
    const std::string folder = dir + "/" + row + "/" + task;
    std::filesystem::create_directories(folder);
    std::ofstream c(folder + "/seed-" + std::to_string(seed) + ".csv");
    c << "task,algo,run,sim_time_s,test_return\n";
    for (const auto& [t, r] : curve) c << task << "," << row << ",1," << t << "," << r << "\n";
    std::ofstream j(folder + "/seed-" + std::to_string(seed) + ".json");
    j << "[\n  {\"task\": \"" << task << "\", \"algo\": \"dyna\", \"runs\": 1, \"rise_mean\": null, \"wall_s\": "
      << wall_s << ", \"max_time_s\": 60, \"k_chosen\": 1234}\n]\n";
}

// A pendulum curve (threshold -1000) that first holds >= -1000 for 3 trials from t = rise.
inline std::vector<std::pair<double, double>> pendulum_curve(double rise) {
    return {{rise / 4, -3000}, {rise / 2, -900}, {rise * 0.75, -2000}, {rise, -950},
            {rise * 1.5, -900}, {rise * 2, -850}, {rise * 3, -840}};
}

}  // namespace rtdyna::testing
