#include "firmware_host/learn/realtime_equivalent.hpp"

#include <fcntl.h>
#include <sys/file.h>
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

namespace rtdyna::fw::learn {
namespace {

// The file: comment lines (#), one `config <identity>` line, and one `k <key>/<task> <K>` line per
// K measured. Line-based text, so that people can read what a sweep's cells ran at.
constexpr const char* kHeader = "# learn run --calibration-file: K for --realtime-equivalent, per measurement and task";

struct CalibrationFile {
    std::string path, identity;
} g_file;

struct Contents {
    std::string error;  // non-empty: not usable
    bool exists = false;
    std::string identity;
    std::map<std::string, uint64_t> k;
};

Contents read_file(const std::string& path) {
    Contents c;
    std::ifstream in(path);
    if (!in) {
        if (errno != ENOENT) c.error = "--calibration-file '" + path + "': cannot read it: " + std::strerror(errno);
        return c;
    }
    c.exists = true;
    auto bad = [&](const std::string& msg) {
        c.error = "--calibration-file '" + path + "'" + msg;
        return c;
    };
    std::string line;
    int n = 0;
    bool config = false;
    while (std::getline(in, line)) {
        ++n;
        if (line.empty() || line[0] == '#') continue;
        const std::string where = ", line " + std::to_string(n) + ": ";
        if (line.rfind("config ", 0) == 0) {
            if (config) return bad(where + "a second config line");
            config = true;
            c.identity = line.substr(7);
            continue;
        }
        std::istringstream ls(line);
        std::string tag, key, value, rest;
        ls >> tag >> key >> value;
        char* e = nullptr;
        errno = 0;
        const unsigned long long v = value.empty() ? 0 : std::strtoull(value.c_str(), &e, 10);
        if (tag != "k" || key.empty() || value.empty() || *e != 0 || value[0] == '-' || errno == ERANGE || v == 0 ||
            (ls >> rest))
            return bad(where + "not 'k <measurement>/<task> <K>' with K >= 1: '" + line + "'");
        if (!c.k.emplace(key, v).second) return bad(where + "a second K for " + key);
    }
    if (in.bad()) return bad(": read error");
    // Our own writes rename a whole file into place, so an empty one was made by hand (`touch`):
    // taken as no measurement yet.
    if (!config && !c.k.empty()) return bad(": Ks without a config line");
    return c;
}

std::string mismatch(const std::string& path, const Contents& c, const std::string& identity) {
    if (!c.exists || c.identity.empty() || c.identity == identity) return "";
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
        std::ofstream out(tmp, std::ios::trunc);
        out << kHeader << "\nconfig " << identity << "\n";
        for (const auto& [key, v] : k) out << "k " << key << " " << v << "\n";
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
    const Contents c = read_file(path);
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
    Contents c;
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
