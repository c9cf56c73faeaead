#pragma once
// Sub-assembly stability: the parts present after an assembly step, simulated under gravity in Simbody with compliant
// contact (elastic foundation on the part meshes, the table as a half-space), the parts the hold gripper holds fixed.
// Every free part must come to rest (rest), at first rest be near its planned pose (settle: a wheel sagging inside its
// shaft clearance settles, a falling part does not), and then stay there (drift).
#include <Eigen/Geometry>
#include <cstddef>
#include <string>
#include <vector>

#include "tandem/planner/executor.h"
#include "tandem/planner/geometry/assembly.h"
#include "tandem/planner/robot/workcell.h"
#include "tandem/planner/sequence.h"
#include "tandem/sim/mass.h"

namespace tandem::sim {

/// A part placed for the stability check: its mesh (assembly frame) at a world pose, fixed (held) or free.
struct PlacedPart {
  const planner::Part* part = nullptr;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();  ///< world ← assembly frame, metres
  bool fixed = false;
};

/// How part–part and part–table contact is computed.
enum class ContactModel {
  /// Penalty contact of points sampled on each free part's surface against the other parts' signed distance fields
  /// (and the table plane), applied as one Simbody force element: cost grows with the sample points only.
  Field,
  /// Simbody's own compliant contact: elastic foundation between the part meshes (ContactGeometry::TriangleMesh) and
  /// against a half-space. Exact on the meshes but slow: its mesh–mesh tracking costs 0.1-1 s per step on the
  /// benchmark parts (bench_verify --contact mesh).
  Mesh,
};

/// Settings of the stability simulation. Both contact models are softer than printed plastic so that a second of
/// simulated time stays cheap; they sink a resting part by micrometres to a tenth of a millimetre, below the 1 mm
/// limit.
struct StabilityOptions {
  double duration = 1.0;  ///< the longest window simulated, s: a part not at rest by then fails "rest"
  /// settle: at first rest, the part's centre at most this far from its planned position (m) and its orientation at
  /// most this far from the planned one (rad).
  double settle_distance = 3e-3;
  double settle_rotation = 5.0 * M_PI / 180.0;
  /// drift: from first rest to the end of the window, the part's centre moves at most this far (m) and it turns at
  /// most this much (rad).
  double drift_distance = 1e-4;
  double drift_rotation = 0.1 * M_PI / 180.0;
  /// Once every free part has come to rest the window goes on this long (within `duration`) to measure drift, s.
  double drift_time = 0.25;
  double density = kPlaDensity;        ///< kg/m³
  ContactModel model = ContactModel::Field;
  double static_friction = 0.5;   ///< PLA on PLA and on a table
  double dynamic_friction = 0.4;  ///< (Mesh model; the Field model uses static_friction throughout)
  /// Mesh model: slip speed where friction reaches its Coulomb value, m/s (a part pushed sideways by a fraction
  /// r < μ of its normal force creeps at r·v/μ). The Field model's friction sticks: a spring per touching point.
  double transition_velocity = 5e-3;
  /// Contact surfaces are moved this far inward, m: any inset is clearance the parts do not have (0.05 mm turned
  /// car's cantilevered wheels 0.3° more), and the Field model already ignores the overlap present at t = 0.
  double contact_inset = 0.0;
  double contact_margin = 2e-3;  ///< Field model: points farther than this from a partner at t = 0 never touch it, m
  double max_edge = 5e-3;        ///< Mesh model: meshes are refined until no edge is longer, m
  // Field model
  double field_stiffness = 1e9;    ///< contact pressure per metre of penetration, Pa/m
  double damping_time = 2e-3;      ///< normal damping = stiffness × this, s
  /// The friction spring of a touching point, as a fraction of its normal stiffness (stiffer is slower to integrate).
  double friction_stiffness = 1.0;
  double sample_spacing = 1.5e-3;  ///< mean distance between a free part's contact points, m
  std::size_t max_points = 6000;   ///< contact points per free part at most
  double field_cell = 1e-3;        ///< distance-field grid spacing, m
  double field_band = 2e-3;        ///< exact distances within this of the surface, m
  // Mesh model
  double stiffness = 1e6;         ///< elastic-foundation layer modulus, Pa
  double thickness = 1e-3;        ///< elastic-foundation layer thickness, m
  double dissipation = 10.0;      ///< Hunt-Crossley dissipation, s/m
  double accuracy = 1e-3;         ///< integrator accuracy (relative)
  double sample_interval = 0.01;  ///< part poses are measured this often, s
  /// A part is at rest once it has moved slower than these speeds on average over rest_time (its speeds at an
  /// instant may be higher: contact chatter in place).
  double rest_speed = 2e-4;          ///< m/s
  double rest_angular_speed = 3e-3;  ///< rad/s (0.17°/s)
  double rest_time = 0.05;           ///< s
  /// The run ends as soon as a part has failed settle or drift (the verdict is decided).
  bool stop_when_decided = true;
};

/// Which bound a part failed: none, not at rest inside the window, settled too far from its planned pose, or drifted
/// after coming to rest.
enum class StabilityBound { None, Rest, Settle, Drift };
/// "", "rest", "settle", "drift".
const char* to_string(StabilityBound bound);
/// The names of to_string back; throws InputError naming `where` otherwise.
StabilityBound parse_stability_bound(const std::string& name, const std::string& where);

/// How one part behaved in its run (a fixed part: zeros).
struct PartStability {
  std::string id;
  bool fixed = false;
  double settle_distance = 0.0;  ///< at first rest (or the run's end, when it never rested), from the planned pose, m
  double settle_rotation = 0.0;  ///< rad
  double drift_distance = 0.0;   ///< largest distance from the first-rest pose until the run's end, m
  double drift_rotation = 0.0;   ///< rad
  double rest_time = -1.0;       ///< simulated time of first rest, s; −1: never at rest
  double speed = 0.0;            ///< at the run's end: of the centre of mass, m/s
  double angular_speed = 0.0;    ///< rad/s
  StabilityBound failed = StabilityBound::None;
};

/// The outcome of one stability run: stable when no free part failed a bound; `reason` names every part that did.
struct StabilityReport {
  bool stable = false;
  std::string reason;
  std::vector<PartStability> parts;  ///< in the order given
  double simulated = 0.0;            ///< s: the window (shorter than the duration once drift is measured or decided)
  bool at_rest = false;              ///< every free part came to rest
  std::size_t steps = 0;             ///< integrator steps taken
};

/// Simulates `parts` resting on the table (the half-space z < table_z) for at most options.duration seconds. Throws
/// InputError when a part is missing or its mesh cannot carry contact (not closed); throws Cancelled.
StabilityReport simulate_stability(const std::vector<PlacedPart>& parts, double table_z,
                                   const StabilityOptions& options, const planner::CancelToken& cancel);

/// The sub-assembly after each step of a sequence: the parts placed so far (the first hold part and every moved
/// part up to this step) at their assembled poses in the workcell, the step's hold part fixed.
std::vector<std::vector<PlacedPart>> sequence_subassemblies(const planner::Assembly& assembly,
                                                            const planner::SequenceResult& sequence,
                                                            const planner::Workcell& workcell);

/// simulate_stability for each sub-assembly, in parallel on `executor`; results by index.
std::vector<StabilityReport> verify_stability(const std::vector<std::vector<PlacedPart>>& subassemblies, double table_z,
                                              const StabilityOptions& options, planner::Executor& executor,
                                              const planner::CancelToken& cancel);

}  // namespace tandem::sim
