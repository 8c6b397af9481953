#pragma once
// A text file read whole, for the files people write and runs leave (board and run TOML, a
// sweep's result files, a report's markdown). Setup code only.
#include <string>

namespace rtdyna::boards {

// The whole file as text; false and `err` (naming the file) when it cannot be read. Only a
// regular file reads: a folder opens, and would otherwise read as an empty text.
bool read_text_file(const std::string& path, std::string& text, std::string& err);

}  // namespace rtdyna::boards
