#include "firmware_host/learn/realtime_equivalent.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>
#include <mutex>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>

#include "firmware_host/learn/calibration_file.hpp"

namespace rtdyna::fw::learn {
namespace {

struct CalibrationFile {
    std::string path, identity;
} g_file;

CalibrationContents read_file(const std::string& path) {
    CalibrationContents c;
    struct stat st {};
    if (::stat(path.c_str(), &st) == 0 && !S_ISREG(st.st_mode)) {
        c.error = "--calibration-file '" + path + "': not a regular file";
        return c;
    }
    std::ifstream in(path, std::ios::binary);
    if (!in) {
        if (errno != ENOENT) c.error = "--calibration-file '" + path + "': cannot read it: " + std::strerror(errno);
        return c;
    }
    std::ostringstream text;
    text << in.rdbuf();
    if (in.bad()) {
        c.error = "--calibration-file '" + path + "': read error";
        return c;
    }
    return parse_calibration(text.str(), "--calibration-file '" + path + "'");
}

std::string mismatch(const std::string& path, const CalibrationContents& c, const std::string& identity) {
    if (!c.config || c.identity == identity) return "";
    return "--calibration-file '" + path + "' holds Ks measured for another configuration (" + c.identity +
           "), not this run's (" + identity + "): give another file, or delete it to measure again";
}

std::string lock_name(const std::string& path) { return path + ".lock"; }

// FILE.lock, created if missing: its descriptor, or -1 and `error` set.
int open_lock(const std::string& path, std::string& error) {
    const int fd = ::open(lock_name(path).c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd < 0) error = "--calibration-file: cannot open '" + lock_name(path) + "': " + std::strerror(errno);
    return fd;
}

// FILE.lock held exclusively for as long as it lives: one process measures, the others wait.
class FileLock {
public:
    explicit FileLock(const std::string& path) {
        const std::string lock = lock_name(path);
        std::string error;
        fd_ = open_lock(path, error);
        if (fd_ < 0) throw std::runtime_error(error);
        if (::flock(fd_, LOCK_EX | LOCK_NB) == 0) return;
        if (errno != EWOULDBLOCK) fail(lock);
        std::printf("[calibration] waiting for another run's measurement in '%s'...\n", path.c_str());
        std::fflush(stdout);
        while (::flock(fd_, LOCK_EX) != 0)
            if (errno != EINTR) fail(lock);
    }
    ~FileLock() { ::close(fd_); }  // closing the descriptor releases the lock
    FileLock(const FileLock&) = delete;
    FileLock& operator=(const FileLock&) = delete;

private:
    [[noreturn]] void fail(const std::string& lock) {
        const int err = errno;
        ::close(fd_);
        throw std::runtime_error("--calibration-file: cannot lock '" + lock + "': " + std::strerror(err));
    }
    int fd_ = -1;
};

void write_file(const std::string& path, const std::string& identity, const std::map<std::string, uint64_t>& k) {
    const std::string tmp = path + ".tmp";
    {
        std::ofstream out(tmp, std::ios::trunc | std::ios::binary);
        out << format_calibration(identity, k);
        out.flush();
        if (!out) throw std::runtime_error("--calibration-file: cannot write '" + tmp + "'");
    }
    if (std::rename(tmp.c_str(), path.c_str()) != 0)
        throw std::runtime_error("--calibration-file: cannot rename '" + tmp + "' to '" + path +
                                 "': " + std::strerror(errno));
}

}  // namespace

std::string use_calibration_file(const std::string& path, const std::string& identity) {
    if (identity.find('\n') != std::string::npos) return "--calibration-file: the configuration's name spans lines";
    const CalibrationContents c = read_file(path);
    if (!c.error.empty()) return c.error;
    if (std::string e = mismatch(path, c, identity); !e.empty()) return e;
    std::string error;
    const int fd = open_lock(path, error);  // a folder that is not there fails now, not after a run's work
    if (fd < 0) return error;
    ::close(fd);
    g_file = {path, identity};
    return "";
}

uint64_t calibrated_k(const RunContext& ctx, const std::string& key, const std::function<uint64_t()>& measure) {
    static std::mutex mu;
    static std::map<std::string, uint64_t> cache;
    std::lock_guard<std::mutex> lk(mu);
    const std::string full = key + "/" + ctx.task.name;
    const auto it = cache.find(full);
    if (it != cache.end()) return it->second;
    std::optional<FileLock> lock;
    CalibrationContents c;
    if (!g_file.path.empty()) {
        lock.emplace(g_file.path);
        c = read_file(g_file.path);  // again: another process may have written it meanwhile
        if (!c.error.empty()) throw std::runtime_error(c.error);
        if (std::string e = mismatch(g_file.path, c, g_file.identity); !e.empty()) throw std::runtime_error(e);
        if (const auto f = c.k.find(full); f != c.k.end()) {
            std::printf("[%s] calibration: K = %llu for %s, measured earlier, from '%s'\n", ctx.task.name,
                        static_cast<unsigned long long>(f->second), key.c_str(), g_file.path.c_str());
            std::fflush(stdout);
            return cache[full] = f->second;
        }
    }
    const uint64_t k = measure();
    // A K of 0 or past --lockstep's bound measured nothing real (e.g. a calibration too short to
    // finish one step): never run on it, nor keep it for later runs.
    if (k < 1 || k > static_cast<uint64_t>(kMaxLockstepK))
        throw std::runtime_error(key + ": the calibration measured K = " + std::to_string(k) +
                                 " per control step, outside [1, " + std::to_string(kMaxLockstepK) +
                                 "]: give --lockstep K, or a longer calibration");
    if (lock) {
        c.k[full] = k;
        write_file(g_file.path, g_file.identity, c.k);
    }
    std::fflush(stdout);
    return cache[full] = k;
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
