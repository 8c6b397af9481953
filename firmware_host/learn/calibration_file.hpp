#pragma once
// The text of a `learn run --calibration-file` (issue 4): comment lines (#), one `config <identity>`
// line, and one `k <key>/<task> <K>` line per K measured. Line-based, so that people can read what
// a sweep's cells ran at. Pure (no file I/O: realtime_equivalent.cpp reads, locks and renames), so
// that the parser can be fuzzed on its own (fuzz/calibration_file_fuzz.cpp).
#include <cstdint>
#include <map>
#include <string>

namespace rtdyna::fw::learn {

struct CalibrationContents {
    std::string error;                  // non-empty: not usable; names the line and what is wrong
    bool config = false;                // a config line was found
    std::string identity;               // its text (the configuration the Ks were measured for)
    std::map<std::string, uint64_t> k;  // "<key>/<task>" -> K >= 1
};

// `name` starts every error ("--calibration-file 'x'"). An empty text (a file made by `touch`) is
// a file with no measurement yet.
CalibrationContents parse_calibration(const std::string& text, const std::string& name);

// What parse_calibration reads back as {config = true, identity, k}. The identity must not span
// lines and the keys must hold no white space (the caller's: see use_calibration_file).
std::string format_calibration(const std::string& identity, const std::map<std::string, uint64_t>& k);

}  // namespace rtdyna::fw::learn
