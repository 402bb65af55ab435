#pragma once
#include <string>

namespace swell::cli {
// Prints a run's parameters and summary. Exit 0, or 2 when the file is not a swell file.
int info_command(const std::string& path);
// The config keys with defaults, units and descriptions, as a Markdown table (docs/config.md).
std::string keys_markdown();
}
