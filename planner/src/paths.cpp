#include "tandem/planner/paths.h"

#include <cstdlib>

namespace tandem::planner {

std::filesystem::path assets_dir() {
  if (const char* env = std::getenv("TANDEM_ASSETS"); env && *env) return env;
  return TANDEM_ASSETS_DEFAULT;
}

std::filesystem::path data_dir() {
  if (const char* env = std::getenv("TANDEM_DATA"); env && *env) return env;
  return TANDEM_DATA_DIR;
}

}  // namespace tandem::planner
