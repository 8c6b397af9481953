#pragma once
// The [virtual] section of a board TOML file (docs/protocols.md): realism of a virtual board.
// Setup only.
#include <string>

#include "boards/virtual/virtual_board.hpp"

namespace rtdyna::boards {

// "" on success (also when the file has no [virtual] section), else one line naming the problem.
// parse_virtual_config: the same on the file's text, `path` naming it in errors.
std::string load_virtual_config(const std::string& path, VirtualConfig& vc);
std::string parse_virtual_config(const std::string& text, const std::string& path, VirtualConfig& vc);

}  // namespace rtdyna::boards
