#pragma once
#include <filesystem>

namespace tandem::planner {

/// Folder of the shared assets (arm URDFs, benchmark assemblies): $TANDEM_ASSETS, else the build-time default
/// (`../shared/assets` beside the source tree). May not exist: callers report what they needed.
std::filesystem::path assets_dir();

/// Folder of tandem's own data files (workcell descriptions).
std::filesystem::path data_dir();

}  // namespace tandem::planner
