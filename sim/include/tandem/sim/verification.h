#pragma once
// The verify stage's result and its document, verification.json ("format": "tandem.verification/3"): the overall
// verdict, every task's measured margins and every assembly step's stability, with an exact round trip.
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "tandem/sim/stability.h"
#include "tandem/sim/tracking.h"

namespace tandem::sim {

/// Everything verification measured: one report per motion task (motion.json order) and per assembly step.
struct Verification {
  std::vector<TaskReport> tasks;
  std::vector<StabilityReport> steps;  ///< assembly order: steps[i] is the sub-assembly after sequence step i

  /// True when every task passes and every step is stable.
  bool pass() const;
  /// One line per failing task or unstable step ("task 3 (move arm, transfer): torque: ..."); empty when it passes.
  std::vector<std::string> failures() const;
};

/// The format string of verification.json; readers of other versions refuse the file (the pipeline re-runs it).
inline constexpr const char* kVerificationFormat = "tandem.verification/3";

/// The tandem.verification/3 document.
nlohmann::json verification_json(const Verification& verification);

/// Reads a tandem.verification/3 document back: verification_json of the result equals the document. Throws
/// InputError naming the field when it is malformed.
Verification verification_from_json(const nlohmann::json& document);

}  // namespace tandem::sim
