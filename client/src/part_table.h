#pragma once
#include <nlohmann/json.hpp>

namespace tandem::client {

/// Prints the part table of a `tandem.report/1` document (sizes in mm, volumes in cm³) to stdout.
void print_part_table(const nlohmann::json& report);
/// Prints the plan of a tandem.sequence/1 document: the steps in assembly order and the objective (f3 in cm).
void print_plan(const nlohmann::json& sequence);

}  // namespace tandem::client
