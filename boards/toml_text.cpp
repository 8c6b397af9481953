#include "boards/toml_text.hpp"

#include <cmath>
#include <cstdio>
#include <sstream>

namespace rtdyna::boards {

void toml_assertion_failed(const char* expr) {
    throw TomlAssertion(std::string("toml++ internal check failed: ") + expr);
}

std::optional<std::string> parse_toml(const std::string& text, const std::string& source, toml::table& out) {
    std::ostringstream os;
    try {
        out = toml::parse(text, source);
        return std::nullopt;
    } catch (const toml::parse_error& e) {
        os << source << ":" << e.source().begin.line << ":" << e.source().begin.column << ": " << e.description();
    } catch (const TomlAssertion& e) {
        os << source << ": not valid TOML (" << e.what() << ")";
    }
    return one_line(os.str());
}

bool finite_number(const toml::node& n, double& out) {
    const auto v = n.value<double>();
    if (!v || !std::isfinite(*v)) return false;
    out = *v;
    return true;
}

std::string one_line(const std::string& text) {
    std::string out;
    for (const char c : text) {
        const auto u = static_cast<unsigned char>(c);
        if (c == '\n') out += "\\n";
        else if (c == '\t') out += "\\t";
        else if (u < 0x20 || u == 0x7f) {
            char hex[5];
            std::snprintf(hex, sizeof hex, "\\x%02x", u);
            out += hex;
        } else out += c;
    }
    return out;
}

std::optional<std::string> unknown_key(const toml::table& t, std::initializer_list<const char*> known,
                                       const std::string& prefix) {
    for (const auto& [k, v] : t) {
        bool found = false;
        for (const char* name : known) found = found || k.str() == name;
        if (found) continue;
        std::string names;
        for (const char* name : known) names += std::string(names.empty() ? "" : ", ") + name;
        return "unknown key '" + one_line(prefix + std::string(k.str())) + "' (keys: " + names + ")";
    }
    return std::nullopt;
}

}  // namespace rtdyna::boards
