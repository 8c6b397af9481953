#include "boards/text_file.hpp"

#include <sys/stat.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>

namespace rtdyna::boards {

bool read_text_file(const std::string& path, std::string& text, std::string& err) {
    struct stat st {};
    if (::stat(path.c_str(), &st) == 0 && !S_ISREG(st.st_mode)) {
        err = path + ": not a regular file";
        return false;
    }
    std::ifstream in(path, std::ios::binary);
    if (!in) {
        err = path + ": cannot read the file: " + std::strerror(errno);
        return false;
    }
    std::ostringstream ss;
    ss << in.rdbuf();
    if (in.bad()) {
        err = path + ": read error";
        return false;
    }
    text = ss.str();
    return true;
}

}  // namespace rtdyna::boards
