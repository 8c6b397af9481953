#include "firmware_host/common/output_file.hpp"

#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>

namespace rtdyna::fw {

namespace fs = std::filesystem;

std::string output_file_problem(const std::string& path) {
    if (path.empty()) return "needs a file name";
    const std::string quoted = "'" + path + "'";
    struct stat st {};
    if (stat(path.c_str(), &st) == 0) {
        if (S_ISDIR(st.st_mode)) return quoted + " is a folder";
        return access(path.c_str(), W_OK) == 0 ? "" : quoted + ": " + std::strerror(errno);
    }
    if (errno != ENOENT) return quoted + ": " + std::strerror(errno);  // e.g. a file used as a folder
    const fs::path parent = fs::path(path).parent_path();
    const std::string dir = parent.empty() ? "." : parent.string();
    if (access(dir.c_str(), W_OK | X_OK) != 0) return quoted + ": its folder '" + dir + "': " + std::strerror(errno);
    return "";
}

bool same_file(const std::string& a, const std::string& b) {
    std::error_code ea, eb;
    if (fs::equivalent(a, b, ea)) return true;  // both exist: hard links too
    // Absolute first: a relative path none of whose parts exists yet is not resolved at all.
    const fs::path ca = fs::weakly_canonical(fs::absolute(a, ea), ea);
    const fs::path cb = fs::weakly_canonical(fs::absolute(b, eb), eb);
    return !ea && !eb && ca == cb;
}

}  // namespace rtdyna::fw
