#include "firmware_host/learn/calibration_file.hpp"

#include <cerrno>
#include <cstdlib>
#include <sstream>

namespace rtdyna::fw::learn {

CalibrationContents parse_calibration(const std::string& text, const std::string& name) {
    CalibrationContents c;
    auto bad = [&](const std::string& msg) {
        c.error = name + msg;
        return c;
    };
    std::istringstream in(text);
    std::string line;
    int n = 0;
    while (std::getline(in, line)) {
        ++n;
        if (line.empty() || line[0] == '#') continue;
        const std::string where = ", line " + std::to_string(n) + ": ";
        if (line.rfind("config ", 0) == 0) {
            if (c.config) return bad(where + "a second config line");
            c.config = true;
            c.identity = line.substr(7);
            continue;
        }
        std::istringstream ls(line);
        std::string tag, key, value, rest;
        ls >> tag >> key >> value;
        char* e = nullptr;
        errno = 0;
        const unsigned long long v = value.empty() ? 0 : std::strtoull(value.c_str(), &e, 10);
        // e must reach the token's end, not only a NUL inside it ("5\0x" is not 5).
        if (tag != "k" || key.empty() || value.empty() || e != value.c_str() + value.size() || value[0] == '-' ||
            errno == ERANGE || v == 0 || (ls >> rest))
            return bad(where + "not 'k <measurement>/<task> <K>' with K >= 1: '" + line + "'");
        if (!c.k.emplace(key, v).second) return bad(where + "a second K for " + key);
    }
    // Our own writes rename a whole file into place, so an empty one was made by hand (`touch`):
    // taken as no measurement yet.
    if (!c.config && !c.k.empty()) return bad(": Ks without a config line");
    return c;
}

std::string format_calibration(const std::string& identity, const std::map<std::string, uint64_t>& k) {
    std::ostringstream out;
    out << "# learn run --calibration-file: K for --realtime-equivalent, per measurement and task\n"
        << "config " << identity << "\n";
    for (const auto& [key, v] : k) out << "k " << key << " " << v << "\n";
    return out.str();
}

}  // namespace rtdyna::fw::learn
