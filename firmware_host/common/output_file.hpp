#pragma once
// A result file a program writes when its work is done, checked before the work starts: a typo in
// its path then costs nothing, and a run that cannot save its results does not run for an hour
// first. Setup code only.
#include <string>

namespace rtdyna::fw {

// "" when `path` can take a result file: a non-empty name, not a folder, in an existing folder we
// may write, and (if it exists) a file we may write. Else why not, naming the path ("'/tmp' is a
// folder"). Creates, opens and truncates nothing. Also a CLI11 check: `->check(output_file_problem)`
// ("--json: '/tmp' is a folder").
std::string output_file_problem(const std::string& path);

// Whether two paths name one file, also when spelt differently ("./f", "../d/f", a symbolic or a
// hard link): the second write would silently replace the first.
bool same_file(const std::string& a, const std::string& b);

}  // namespace rtdyna::fw
