// libFuzzer harness: `learn report`'s readers of a sweep's result files, a run's curve CSV and the
// numbers of its JSON (written by `learn run`, but read back from whatever a killed or hand-edited
// run left). A curve it accepts is finite; a number it reads is finite (or absent).
// Input: the CSV text, then a NUL, then the JSON text.
// fuzz-links: firmware_host/learn/report_core.cpp firmware_host/learn/task_settings.cpp learner/statistics.cpp boards/text_file.cpp
// fuzz-max-len: 2048
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "firmware_host/learn/report_core.hpp"

using namespace rtdyna;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    const char* text = reinterpret_cast<const char*>(data);
    const char* nul = static_cast<const char*>(std::memchr(text, 0, size));
    const std::string csv(text, nul ? static_cast<std::size_t>(nul - text) : size);
    const std::string json = nul ? std::string(nul + 1, size - csv.size() - 1) : std::string();
    std::vector<learner::CurvePoint> curve;
    if (fw::learn::parse_curve_csv(csv, curve))
        for (const auto& p : curve)
            if (!std::isfinite(p.sim_time_s) || !std::isfinite(p.test_return)) std::abort();
    for (const char* key : {"wall_s", "max_time_s", "k_chosen", "k_per_step"})
        if (const auto v = fw::learn::json_number(json, key); v && !std::isfinite(*v)) std::abort();
    return 0;
}
