#pragma once
// A choice flag's names and values, listed once: a command validates its text with choose() and
// reads the value with it (learn run's DYNA flags, the LWR options of run, model-error and
// bench-planning).
#include <cstddef>
#include <string>

namespace rtdyna::fw::learn {

template <class E>
struct Choice {
    const char* name;
    E value;
};

// The value named `text` into out. Empty on success, else the error naming every choice; out is
// left unchanged then.
template <class C, std::size_t N, class E>
std::string choose(const char* flag, const std::string& text, const C (&choices)[N], E& out) {
    for (const auto& c : choices)
        if (text == c.name) {
            out = c.value;
            return {};
        }
    std::string names;
    for (std::size_t i = 0; i < N; ++i)
        names += std::string(i == 0 ? "" : i + 1 == N ? " or " : ", ") + "'" + choices[i].name + "'";
    return std::string(flag) + " must be " + names + " (got '" + text + "')";
}

}  // namespace rtdyna::fw::learn
