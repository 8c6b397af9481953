#include "firmware_host/learn/realtime_equivalent.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <mutex>
#include <string>

namespace rtdyna::fw::learn {

uint64_t calibrated_k(const RunContext& ctx, const std::string& key, const std::function<uint64_t()>& measure) {
    static std::mutex mu;
    static std::map<std::string, uint64_t> cache;
    std::lock_guard<std::mutex> lk(mu);
    const std::string full = key + "/" + ctx.task.name;
    const auto it = cache.find(full);
    if (it != cache.end()) return it->second;
    const uint64_t k = measure();
    std::fflush(stdout);
    cache[full] = k;
    return k;
}

uint64_t realtime_equivalent_k(const RunContext& ctx, const char* algo, long calibrate_size,
                               const std::function<double(long size)>& rate,
                               const std::function<void(double rate, long size, uint64_t k)>& report) {
    return calibrated_k(ctx, algo, [&] {
        long size = calibrate_size;
        if (size < 0)
            size = std::min(10000L, std::max(100L, std::lround(ctx.max_time_s / ctx.problem.control_step_s)));
        const double r = rate(size);
        const uint64_t k = static_cast<uint64_t>(std::llround(r * ctx.problem.control_step_s));
        report(r, size, k);
        return k;
    });
}

}  // namespace rtdyna::fw::learn
