// libFuzzer harness: a run configuration file (rtdyna --config) on arbitrary text, through the
// steps load_config takes: the board it names, that board's defaults, the file's keys, and then
// the cross-field checks. Nothing may throw or trip the sanitizers, and every error is one line.
// fuzz-links: firmware_host/common/run_config.cpp firmware_host/common/output_file.cpp boards/toml_text.cpp boards/text_file.cpp
// fuzz-max-len: 4096
#include <cstdint>
#include <cstdlib>
#include <string>

#include "firmware_host/common/run_config.hpp"

using namespace rtdyna::fw;

namespace {

void one_line(const ConfigError& e) {
    if (e.message.empty() || e.message.find('\n') != std::string::npos) std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    const std::string text(reinterpret_cast<const char*>(data), size);
    Config cfg;
    const std::optional<std::string> board = peek_board(text);
    if (auto e = apply_board_defaults(cfg, board && !board->empty() ? *board : cfg.run.board)) return one_line(*e), 0;
    if (auto e = apply_toml(cfg, text, "fuzz.toml")) {
        if (e->message.find("fuzz.toml") == std::string::npos) std::abort();  // names the file
        return one_line(*e), 0;
    }
    if (auto e = validate(cfg)) one_line(*e);
    return 0;
}
