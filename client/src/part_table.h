#pragma once
#include <nlohmann/json.hpp>

namespace tandem::client {

/// Prints the part table of a `tandem.report/1` document (sizes in mm, volumes in cm³) to stdout.
void print_part_table(const nlohmann::json& report);

}  // namespace tandem::client
