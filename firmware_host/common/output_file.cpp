#include "firmware_host/common/output_file.hpp"

#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <climits>
#include <cstdlib>
#include <cstring>

namespace rtdyna::fw {

std::string check_output_file(const std::string& flag, const std::string& path) {
    const std::string what = flag + " '" + path + "': ";
    if (path.empty()) return flag + ": needs a file name";
    if (path.back() == '/') return what + "names a folder, not a file";
    struct stat st {};
    if (stat(path.c_str(), &st) == 0) {
        if (S_ISDIR(st.st_mode)) return what + "is a folder";
        if (access(path.c_str(), W_OK) != 0) return what + std::strerror(errno);
        return "";
    }
    if (errno != ENOENT) return what + std::strerror(errno);  // e.g. a part of the path is a file
    const std::size_t slash = path.rfind('/');
    const std::string dir = slash == std::string::npos ? "." : slash == 0 ? "/" : path.substr(0, slash);
    if (stat(dir.c_str(), &st) != 0) return what + "its folder '" + dir + "': " + std::strerror(errno);
    if (!S_ISDIR(st.st_mode)) return what + "'" + dir + "' is not a folder";
    if (access(dir.c_str(), W_OK | X_OK) != 0) return what + "its folder '" + dir + "': " + std::strerror(errno);
    return "";
}

namespace {

// The path with its folder resolved (links, "..", "."), for a file that need not exist yet.
std::string resolved(const std::string& path) {
    const std::size_t slash = path.rfind('/');
    const std::string dir = slash == std::string::npos ? "." : slash == 0 ? "/" : path.substr(0, slash);
    char buf[PATH_MAX];
    if (!realpath(dir.c_str(), buf)) return path;
    return std::string(buf) + "/" + path.substr(slash == std::string::npos ? 0 : slash + 1);
}

}  // namespace

bool same_file(const std::string& a, const std::string& b) {
    struct stat sa {}, sb {};
    if (stat(a.c_str(), &sa) == 0 && stat(b.c_str(), &sb) == 0)  // hard links too
        return sa.st_dev == sb.st_dev && sa.st_ino == sb.st_ino;
    return a == b || resolved(a) == resolved(b);
}

}  // namespace rtdyna::fw
