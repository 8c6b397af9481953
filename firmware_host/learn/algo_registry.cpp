#include "firmware_host/learn/algo_registry.hpp"

#include <CLI/CLI.hpp>

#include <algorithm>
#include <list>

namespace rtdyna::fw::learn {

namespace {
// A function-local static: registrations run during static initialisation of other files.
// std::list keeps element addresses stable.
std::list<AlgoInfo>& storage() {
    static std::list<AlgoInfo> algos;
    return algos;
}
}  // namespace

bool register_algo(AlgoInfo info) {
    auto& s = storage();
    for (auto& a : s)
        if (a.name == info.name) {
            a = std::move(info);
            return true;
        }
    s.push_back(std::move(info));
    return true;
}

const AlgoInfo* find_algo(std::string_view name) {
    for (const auto& a : storage())
        if (a.name == name) return &a;
    return nullptr;
}

std::string foreign_option(const CLI::App& run, const std::string& algo) {
    const AlgoInfo* selected = find_algo(algo);
    if (!selected) return "";  // run_command names the unknown algorithm
    for (const CLI::Option* o : run.get_options()) {
        const AlgoInfo* owner = find_algo(o->get_group());
        if (o->count() == 0 || !owner || owner == selected) continue;
        const auto& b = selected->borrowed_options;
        if (std::find(b.begin(), b.end(), o->get_name()) != b.end()) continue;
        return o->get_name() + " is an option of --algo " + owner->name + ", not of --algo " + algo;
    }
    return "";
}

std::vector<const AlgoInfo*> all_algos() {
    std::vector<const AlgoInfo*> v;
    for (const auto& a : storage()) v.push_back(&a);
    std::sort(v.begin(), v.end(), [](const AlgoInfo* x, const AlgoInfo* y) { return x->name < y->name; });
    return v;
}

}  // namespace rtdyna::fw::learn
