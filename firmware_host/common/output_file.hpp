#pragma once
// A result file a program writes when its work is done, checked before the work starts: a typo in
// its path then costs nothing, and a run that cannot save its results does not run for an hour
// first. Setup code only.
#include <string>

namespace rtdyna::fw {

// "" when `path` can be written: a non-empty name, not a folder, in an existing folder we may
// write, and (if it exists) a file we may write. Else the error, "<flag> '<path>': <why>".
// Checks only: no file is created or truncated.
std::string check_output_file(const std::string& flag, const std::string& path);

// For CLI11's Option::check on a file option: an empty name, which would silently write nothing,
// is refused ("needs a file name").
inline std::string nonempty_file_name(const std::string& name) { return name.empty() ? "needs a file name" : ""; }

// Whether two paths name one file: the same text, or the same existing file by another name.
bool same_file(const std::string& a, const std::string& b);

}  // namespace rtdyna::fw
