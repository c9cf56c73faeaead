#pragma once
#include <fcl/geometry/bvh/BVH_model.h>
#include <fcl/math/bv/OBBRSS.h>

#include <filesystem>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "tandem/planner/executor.h"
#include "tandem/planner/geometry/formats.h"
#include "tandem/planner/geometry/mesh.h"
#include "tandem/planner/geometry/repair.h"

namespace tandem::planner {

/// Length unit a mesh file is written in.
enum class LengthUnit { Millimetre, Centimetre, Metre };

/// Metres per one `unit`.
double metres_per(LengthUnit unit);
const char* unit_name(LengthUnit unit);
/// Parses "mm", "cm" or "m"; throws InputError naming `where` otherwise.
LengthUnit parse_unit(const std::string& text, const std::string& where);

using Bvh = fcl::BVHModel<fcl::OBBRSSd>;

/// One rigid part in its assembled pose (assembly frame, metres; the table top is z = 0).
struct Part {
  std::string id;                   ///< file stem; for a file holding several parts, see `object`
  std::filesystem::path file;       ///< source mesh or STEP file
  std::string object;               ///< name of the part inside `file` (STEP product, OBJ object); "" = the file
  std::string file_unit;            ///< length unit a STEP file declares ("millimetre", ...); "" for mesh files
  TriMesh mesh;                     ///< merged, outward oriented, metres
  MeshStats stats;
  std::shared_ptr<const Bvh> bvh;   ///< FCL BVH over `mesh`, built once and shared read-only
  std::optional<RepairReport> repair;  ///< what repair changed, when repair was on
};

/// Tessellation of STEP B-rep surfaces (BRepMesh_IncrementalMesh): chord deviation (metres) and angle (radians).
struct StepOptions {
  double linear_deflection_m = 5e-5;
  double angular_deflection_rad = 0.5;
};

/// Limits and tolerances applied while loading; defaults as documented in the README.
struct LoadOptions {
  std::optional<LengthUnit> unit;       ///< overrides assembly.json / config.json when set
  std::size_t max_parts = 64;
  std::size_t max_triangles = 2'000'000;  ///< over all parts
  double min_size_m = 1e-3;             ///< smallest plausible bounding-box extent (largest axis)
  double max_size_m = 5.0;              ///< largest plausible bounding-box extent
  double max_penetration_m = 5e-4;      ///< deeper initial interpenetration between two parts is an error
  bool repair = false;                  ///< repair every mesh (also when assembly.json says "repair": true)
  RepairOptions repair_options;         ///< assembly.json "repair_tolerance" / "repair_max_hole" override these
  bool split_objects = false;           ///< each object of a mesh file is a part (also "split_objects": true)
  StepOptions step;                     ///< assembly.json "linear_deflection" / "angular_deflection" override
  /// Per-stage options of the request (`--option STAGE.KEY=VALUE`), merged key by key over assembly.json's
  /// "stage_options": {stage name: {key: value}}.
  nlohmann::json stage_options = nlohmann::json::object();
};

/// Two parts whose bounding boxes touch at load, with their deepest initial interpenetration (metres).
struct PairContact {
  std::string a, b;
  double penetration_m = 0.0;
};

/// A loaded assembly: parts sorted by id (as strings), plus the settings read from assembly.json / config.json.
struct Assembly {
  std::filesystem::path dir;
  std::vector<Part> parts;
  LengthUnit unit = LengthUnit::Centimetre;
  std::string unit_source;                  ///< "--unit", "assembly.json", "config.json" or "default"
  std::optional<std::string> base_part;     ///< from assembly.json "base_part"
  double contact_eps_m = 1e-3;              ///< contact distance (Fabrica contact_eps, default 0.1 cm)
  std::vector<std::pair<std::string, std::string>> extra_precedence;  ///< [before, after] pairs
  /// Extra candidate disassembly directions per part id (unit vectors, assembly frame), from assembly.json.
  std::map<std::string, std::vector<Eigen::Vector3d>> directions;
  std::vector<std::string> warnings;
  /// Deepest initial interpenetration per touching pair (metres), measured at load: later stages tolerate it.
  std::vector<PairContact> contacts;
  /// Wall time of each loading phase (name, seconds).
  std::vector<std::pair<std::string, double>> timings;
  bool repair = false;              ///< meshes were repaired before validation (Part::repair says what changed)
  std::optional<StepOptions> step;  ///< the tessellation used, when a STEP file was read
  /// Options a request gives stages, {stage name: {key: value}} (assembly.json "stage_options" and the
  /// LoadOptions' ones over it); each stage checks its own, the pipeline that every name is a stage.
  nlohmann::json stage_options = nlohmann::json::object();

  const Part* find(const std::string& id) const;
  std::size_t triangle_count() const;
};



/// Loads and validates an assembly: a folder with one file per part (a STEP file may hold several parts), or one
/// STEP file (with the assembly.json / config.json beside it); throws InputError naming file, part and expected vs
/// got.
Assembly load_assembly(const std::filesystem::path& path, const LoadOptions& options, Executor& executor,
                       const CancelToken& cancel);

/// Loads one mesh file through assimp (all meshes of the file merged), scaled by `metres_per_unit`,
/// duplicate vertices merged; no validation beyond readability.
TriMesh read_mesh_file(const std::filesystem::path& file, double metres_per_unit);

/// Builds the FCL BVH of a mesh.
std::shared_ptr<const Bvh> build_bvh(const TriMesh& mesh);

}  // namespace tandem::planner
