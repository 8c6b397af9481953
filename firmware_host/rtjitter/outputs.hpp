#pragma once
// The checks on rtjitter's output files (--histfile, --json), made before the measurement: a path
// that cannot take the results would otherwise only fail after the whole run, and its figures
// would be lost.
#include <string>

namespace rtdyna::fw::rtjitter {

// Why `path` cannot take an output, naming it ("" if it can). Creates, opens and truncates
// nothing: an existing file must be writable, a new one needs a directory that takes new entries.
std::string output_path_error(const std::string& path);

// Whether two output paths name one file, also when spelt differently ("./f", a symlink or a
// hard link): the second write would silently replace the first.
bool same_file(const std::string& a, const std::string& b);

}  // namespace rtdyna::fw::rtjitter
