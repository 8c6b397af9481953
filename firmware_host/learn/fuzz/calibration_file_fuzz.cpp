// libFuzzer harness: the `learn run --calibration-file` parser on arbitrary text. Whatever it
// accepts with a config line must format and parse back to the same identity and Ks, so a file a
// run rewrites (adding its K) keeps every K it held.
// fuzz-links: firmware_host/learn/calibration_file.cpp
// fuzz-max-len: 1024
#include <cstdint>
#include <cstdlib>
#include <string>

#include "firmware_host/learn/calibration_file.hpp"

using namespace rtdyna::fw::learn;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    const std::string text(reinterpret_cast<const char*>(data), size);
    const CalibrationContents c = parse_calibration(text, "fuzz");
    if (!c.error.empty()) {
        if (c.error.rfind("fuzz", 0) != 0) std::abort();  // every error names the file
        return 0;
    }
    for (const auto& [key, k] : c.k)
        if (k == 0 || key.empty()) std::abort();
    if (!c.config) {
        if (!c.k.empty()) std::abort();
        return 0;
    }
    const CalibrationContents back = parse_calibration(format_calibration(c.identity, c.k), "fuzz");
    if (!back.error.empty() || !back.config || back.identity != c.identity || back.k != c.k) std::abort();
    return 0;
}
