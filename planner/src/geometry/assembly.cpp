#include "tandem/planner/geometry/assembly.h"

#include <algorithm>
#include <array>
#include <boost/pending/disjoint_sets.hpp>
#include <chrono>
#include <cmath>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "readers.h"
#include "tandem/planner/error.h"
#include "tandem/planner/geometry/solid.h"
#include "tandem/planner/json.h"
#include "tandem/planner/clock.h"

namespace tandem::planner {
namespace fs = std::filesystem;
using Json = nlohmann::json;

double metres_per(LengthUnit unit) {
  switch (unit) {
    case LengthUnit::Millimetre:
      return 1e-3;
    case LengthUnit::Centimetre:
      return 1e-2;
    case LengthUnit::Metre:
      return 1.0;
  }
  return 1.0;
}

const char* unit_name(LengthUnit unit) {
  switch (unit) {
    case LengthUnit::Millimetre:
      return "mm";
    case LengthUnit::Centimetre:
      return "cm";
    case LengthUnit::Metre:
      return "m";
  }
  return "?";
}

LengthUnit parse_unit(const std::string& text, const std::string& where) {
  if (text == "mm") return LengthUnit::Millimetre;
  if (text == "cm") return LengthUnit::Centimetre;
  if (text == "m") return LengthUnit::Metre;
  throw InputError(where + ": unknown unit '" + text + "', expected one of mm, cm, m");
}

const Part* Assembly::find(const std::string& id) const {
  for (const auto& p : parts)
    if (p.id == id) return &p;
  return nullptr;
}

std::size_t Assembly::triangle_count() const {
  std::size_t n = 0;
  for (const auto& p : parts) n += p.mesh.faces.size();
  return n;
}

std::shared_ptr<const Bvh> build_bvh(const TriMesh& mesh) {
  auto bvh = std::make_shared<Bvh>();
  std::vector<fcl::Vector3d> v(mesh.vertices.begin(), mesh.vertices.end());
  std::vector<fcl::Triangle> t;
  t.reserve(mesh.faces.size());
  for (const auto& f : mesh.faces) t.emplace_back(f[0], f[1], f[2]);
  bvh->beginModel(static_cast<int>(t.size()), static_cast<int>(v.size()));
  bvh->addSubModel(v, t);
  bvh->endModel();
  bvh->computeLocalAABB();
  return bvh;
}

namespace {

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}

std::string mm(double metres) {
  std::ostringstream o;
  o.precision(4);
  o << metres * 1e3 << " mm";
  return o.str();
}

/// Reads `key` of `obj` as T, or throws naming the file, the field and the expected vs found type.
template <class T>
std::optional<T> field(const Json& obj, const char* key, const fs::path& file, const char* expected) {
  auto it = obj.find(key);
  if (it == obj.end()) return std::nullopt;
  try {
    return it->get<T>();
  } catch (const Json::exception&) {
    throw InputError(file.string() + ": field '" + key + "' must be " + expected + ", got " + it->dump());
  }
}

/// A positive length of assembly.json, in the declared unit.
std::optional<double> positive(const Json& j, const char* key, const fs::path& file) {
  auto v = field<double>(j, key, file, "a number (length in the assembly unit)");
  if (v && !(*v > 0)) throw InputError(file.string() + ": field '" + key + "' must be > 0, got " + std::to_string(*v));
  return v;
}

/// What assembly.json / config.json (and --unit) say; lengths in the declared unit.
struct Settings {
  std::optional<LengthUnit> unit;
  std::string unit_source;
  std::optional<std::string> base_part;
  std::optional<double> contact_eps;      // in the declared unit
  std::optional<double> max_penetration;  // in the declared unit
  std::vector<std::pair<std::string, std::string>> precedence;
  std::map<std::string, std::vector<Eigen::Vector3d>> directions;
  std::vector<std::string> warnings;
  bool repair = false;
  std::optional<double> repair_tolerance, repair_max_hole;  // in the declared unit
  bool split_objects = false;
  Json stage_options = Json::object();
  std::optional<double> linear_deflection;   // in the declared unit
  std::optional<double> angular_deflection;  // radians
};

void read_settings(const fs::path& file, bool fabrica, Settings& s) {
  const Json j = codec::read_json_file(file);
  if (!j.is_object()) throw InputError(file.string() + ": expected a JSON object, got " + std::string(j.type_name()));
  static const std::vector<std::string> known_assembly{
      "unit",          "base_part",         "contact_eps",       "precedence", "max_penetration",  "format",
      "name",          "description",       "directions",        "repair",     "repair_tolerance", "repair_max_hole",
      "split_objects", "linear_deflection", "angular_deflection", "stage_options"};
  static const std::vector<std::string> known_fabrica{"contact_eps", "col_th_path", "min_sep", "col_th_stable",
                                                      "precedence"};
  const auto& known = fabrica ? known_fabrica : known_assembly;
  for (auto it = j.begin(); it != j.end(); ++it)
    if (std::find(known.begin(), known.end(), it.key()) == known.end())
      s.warnings.push_back(file.filename().string() + ": unknown field '" + it.key() + "' ignored");
  if (!fabrica) {
    if (auto u = field<std::string>(j, "unit", file, "a string (mm, cm or m)")) {
      s.unit = parse_unit(*u, file.string() + ": field 'unit'");
      s.unit_source = "assembly.json";
    }
    if (auto b = field<std::string>(j, "base_part", file, "a part id (string)")) s.base_part = *b;
    if (auto m = field<double>(j, "max_penetration", file, "a number (length in the assembly unit)")) {
      if (!(*m >= 0))
        throw InputError(file.string() + ": field 'max_penetration' must be >= 0, got " + std::to_string(*m));
      s.max_penetration = *m;
    }
    if (auto d = field<std::map<std::string, std::vector<std::array<double, 3>>>>(
            j, "directions", file, "an object mapping part ids to lists of [x, y, z] directions")) {
      for (const auto& [id, list] : *d)
        for (const auto& v : list) {
          const Eigen::Vector3d dir(v[0], v[1], v[2]);
          if (!dir.allFinite() || dir.norm() < 1e-9)
            throw InputError(file.string() + ": field 'directions' of part '" + id +
                             "' must hold non-zero [x, y, z] vectors, got [" + std::to_string(v[0]) + ", " +
                             std::to_string(v[1]) + ", " + std::to_string(v[2]) + "]");
          s.directions[id].push_back(dir.normalized());
        }
    }
    // Intake (issue #16): repair, object splitting and STEP tessellation.
    if (auto r = field<bool>(j, "repair", file, "true or false")) s.repair = *r;
    s.repair_tolerance = positive(j, "repair_tolerance", file);
    s.repair_max_hole = positive(j, "repair_max_hole", file);
    if (auto o = field<bool>(j, "split_objects", file, "true or false")) s.split_objects = *o;
    if (j.contains("stage_options")) {
      const Json& so = j.at("stage_options");
      bool ok = so.is_object();
      for (auto it = so.begin(); ok && it != so.end(); ++it) ok = it.value().is_object();
      if (!ok)
        throw InputError(file.string() + ": field 'stage_options' must map stage names to objects of options " +
                         "({\"insertion\": {\"train_insertion\": 200000}}), got " + so.dump());
      s.stage_options = so;
    }
    s.linear_deflection = positive(j, "linear_deflection", file);
    if (auto a = field<double>(j, "angular_deflection", file, "a number (radians)")) {
      if (!(*a > 0 && *a < M_PI))
        throw InputError(file.string() + ": field 'angular_deflection' must be in (0, pi) radians, got " +
                         std::to_string(*a));
      s.angular_deflection = *a;
    }
  } else if (!s.unit) {
    s.unit = LengthUnit::Centimetre;  // the Fabrica convention
    s.unit_source = "config.json";
  }
  if (auto c = field<double>(j, "contact_eps", file, "a number (length in the assembly unit)")) {
    if (!(*c > 0)) throw InputError(file.string() + ": field 'contact_eps' must be > 0, got " + std::to_string(*c));
    if (!s.contact_eps) s.contact_eps = *c;
  }
  if (auto p = field<std::vector<std::vector<std::string>>>(j, "precedence", file,
                                                            "a list of [before, after] part id pairs")) {
    for (const auto& pair : *p) {
      if (pair.size() != 2)
        throw InputError(file.string() + ": field 'precedence' entries must be [before, after], got " +
                         std::to_string(pair.size()) + " ids");
      s.precedence.emplace_back(pair[0], pair[1]);
    }
  }
}

// ---- phase 1: settings ----

/// assembly.json, then --unit, then config.json (the first to declare something wins, --unit over assembly.json).
Settings read_assembly_settings(const fs::path& dir, const LoadOptions& options) {
  Settings settings;
  if (options.unit) {
    settings.unit = options.unit;
    settings.unit_source = "--unit";
  }
  if (fs::exists(dir / "assembly.json")) read_settings(dir / "assembly.json", false, settings);
  if (options.unit && settings.unit != options.unit) {
    settings.warnings.push_back(std::string("--unit ") + unit_name(*options.unit) + " overrides assembly.json unit " +
                                unit_name(*settings.unit));
    settings.unit = options.unit;
    settings.unit_source = "--unit";
  }
  if (fs::exists(dir / "config.json")) read_settings(dir / "config.json", true, settings);
  return settings;
}

/// The unit of the mesh files and of assembly.json lengths. STEP files declare their own, so --unit is refused for
/// them; an input of STEP files only has its assembly.json lengths in mm unless "unit" says otherwise.
void resolve_unit(Settings& settings, const std::vector<fs::path>& files, const LoadOptions& options) {
  const auto step = std::find_if(files.begin(), files.end(), [](const fs::path& f) { return is_step_file(f); });
  if (options.unit && step != files.end())
    throw InputError(std::string("--unit ") + unit_name(*options.unit) + ": " + step->filename().string() +
                     " is a STEP file, which declares its own length unit; drop --unit (mesh files beside STEP files "
                     "take \"unit\" from assembly.json)");
  if (settings.unit) return;
  if (std::all_of(files.begin(), files.end(), [](const fs::path& f) { return is_step_file(f); })) {
    settings.unit = LengthUnit::Millimetre;
    settings.unit_source = "STEP";
    return;
  }
  settings.unit = LengthUnit::Centimetre;
  settings.unit_source = "default";
  settings.warnings.push_back(
      "no unit declared (assembly.json \"unit\" or --unit): assuming cm, the Fabrica "
      "convention");
}

// ---- phase 2: the part files ----

/// Where the settings files are and which files hold parts: a folder's part files (sorted by id), or one STEP file.
struct Input {
  fs::path settings_dir;
  std::vector<fs::path> files;
};

Input list_part_files(const fs::path& path, const LoadOptions& options) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw InputError(path.string() + ": assembly folder does not exist");
  if (!fs::is_directory(path, ec)) {
    if (is_step_file(path)) return {path.parent_path().empty() ? fs::path(".") : path.parent_path(), {path}};
    throw InputError(path.string() +
                     ": expected an assembly folder, got a file (a single file is read as an "
                     "assembly only when it is STEP: .step or .stp)");
  }
  // One file per part; the part id is the file stem.
  std::map<std::string, fs::path> files;
  for (const auto& entry : fs::directory_iterator(path, ec)) {
    if (!entry.is_regular_file()) continue;
    const std::string ext = lower(entry.path().extension().string());
    if (std::find(mesh_extensions().begin(), mesh_extensions().end(), ext) == mesh_extensions().end()) continue;
    const std::string id = entry.path().stem().string();
    auto [it, inserted] = files.emplace(id, entry.path());
    if (!inserted) {
      std::string a = it->second.filename().string(), b = entry.path().filename().string();
      if (b < a) std::swap(a, b);
      throw InputError(path.string() + ": duplicate part id '" + id + "': files " + a + " and " + b +
                       " have the same stem");
    }
  }
  if (ec) throw InputError(path.string() + ": cannot list the folder (" + ec.message() + ")");
  if (files.empty()) {
    std::string list;
    for (const auto& e : mesh_extensions()) list += " " + e;
    throw InputError(path.string() + ": no mesh files (expected one file per part, one of" + list + ")");
  }
  if (files.size() > options.max_parts)
    throw InputError(path.string() + ": too many parts (limit " + std::to_string(options.max_parts) + ", got " +
                     std::to_string(files.size()) + ")");
  Input in{path, {}};
  for (auto& [id, file] : files) in.files.push_back(std::move(file));
  return in;
}

// ---- phase 3: reading ----

/// One part to validate: a whole mesh file (read in phase 4), or one object or solid already read from its file.
struct PartInput {
  std::string id;
  fs::path file;
  std::string object;
  std::string file_unit;
  std::optional<TriMesh> mesh;  // metres; read from `file` when empty
};

/// `name` with every run of characters outside [A-Za-z0-9_.-] replaced by '_', no leading '.', '_' or '-'.
std::string sanitize_id(const std::string& name) {
  std::string out;
  for (const unsigned char c : name) {
    if (std::isalnum(c) || c == '_' || c == '-' || c == '.')
      out += static_cast<char>(c);
    else if (out.empty() || out.back() != '_')
      out += '_';
  }
  const auto first = out.find_first_not_of("._-");
  out = first == std::string::npos ? "" : out.substr(first);
  while (!out.empty() && out.back() == '_') out.pop_back();
  return out.substr(0, 64);
}

/// Ids for the parts of one file: the file stem when it holds one part; else each name sanitised (the index in the
/// file when it has none) after `prefix`, and names that repeat numbered in file order (leg_1, leg_2, ...).
std::vector<std::string> part_ids(const std::string& stem, const std::string& prefix,
                                  const std::vector<std::string>& names) {
  if (names.size() == 1) return {stem};
  std::vector<std::string> base(names.size());
  std::map<std::string, int> count;
  for (std::size_t i = 0; i < names.size(); ++i) {
    const std::string clean = sanitize_id(names[i]);
    base[i] = prefix + (clean.empty() ? std::to_string(i) : clean);
    ++count[base[i]];
  }
  std::vector<std::string> ids(names.size());
  std::map<std::string, int> used;
  for (std::size_t i = 0; i < names.size(); ++i)
    if (count[base[i]] == 1) ids[i] = base[i], used[ids[i]] = 1;
  std::map<std::string, int> next;
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (!ids[i].empty()) continue;
    do ids[i] = base[i] + "_" + std::to_string(++next[base[i]]);
    while (used.count(ids[i]));
    used[ids[i]] = 1;
  }
  return ids;
}

/// The parts one file holds. Mesh files stay unread unless their objects are split (phase 4 reads them, as it
/// always has); STEP files are read and tessellated here.
std::vector<PartInput> read_part_file(const fs::path& file, double metres_per_unit, const LoadOptions& opt,
                                      const Settings& s, std::vector<std::string>& warnings) {
  const std::string stem = file.stem().string();
  std::vector<PartInput> out;
  if (is_step_file(file)) {
    StepContents step = read_step_file(file, opt.step);
    if (step.free_faces)
      warnings.push_back(file.string() + ": " + std::to_string(step.free_faces) +
                         " faces belong to no shell or solid and were left out");
    std::vector<std::string> names;
    for (const auto& solid : step.solids) names.push_back(solid.product);
    const auto ids = part_ids(stem, "", names);
    for (std::size_t i = 0; i < step.solids.size(); ++i)
      out.push_back({ids[i], file, step.solids[i].product, step.length_unit, std::move(step.solids[i].mesh)});
  } else if (s.split_objects) {
    std::vector<MeshObject> objects = read_mesh_objects(file, metres_per_unit);
    if (objects.size() <= 1) return {{stem, file, "", "", std::nullopt}};
    std::vector<std::string> names;
    for (const auto& o : objects) names.push_back(o.name);
    const auto ids = part_ids(stem, stem + ".", names);
    for (std::size_t i = 0; i < objects.size(); ++i)
      out.push_back({ids[i], file, objects[i].name, "", std::move(objects[i].mesh)});
  } else {
    out.push_back({stem, file, "", "", std::nullopt});
  }
  return out;
}

/// Reads every part file (in parallel) into the list of parts, sorted by id; throws naming every file that failed,
/// ids that two files both give, and a part count over the limit.
std::vector<PartInput> read_parts(const Input& in, double metres_per_unit, const LoadOptions& opt, Settings& settings,
                                  Executor& executor, const CancelToken& cancel) {
  struct FileResult {
    std::vector<PartInput> parts;
    std::vector<std::string> warnings;
    std::string error;
  };
  std::vector<FileResult> results(in.files.size());
  executor.parallel_for(in.files.size(), [&](std::size_t i) {
    if (cancel.cancelled()) return;
    try {
      results[i].parts = read_part_file(in.files[i], metres_per_unit, opt, settings, results[i].warnings);
    } catch (const InputError& e) {
      results[i].error = e.what();
    }
  });
  cancel.throw_if_cancelled();
  std::vector<std::string> errors;
  std::vector<PartInput> parts;
  for (auto& r : results) {
    if (!r.error.empty()) errors.push_back(r.error);
    settings.warnings.insert(settings.warnings.end(), r.warnings.begin(), r.warnings.end());
    for (auto& p : r.parts) parts.push_back(std::move(p));
  }
  if (!errors.empty()) {
    std::string msg = errors.size() == 1 ? errors[0] : std::to_string(errors.size()) + " files failed to load: ";
    if (errors.size() > 1)
      for (std::size_t k = 0; k < errors.size(); ++k) msg += (k ? "; " : "") + errors[k];
    throw InputError(msg);
  }
  std::stable_sort(parts.begin(), parts.end(), [](const PartInput& a, const PartInput& b) { return a.id < b.id; });
  for (std::size_t i = 1; i < parts.size(); ++i)
    if (parts[i].id == parts[i - 1].id)
      throw InputError(in.settings_dir.string() + ": duplicate part id '" + parts[i].id + "': in " +
                       parts[i - 1].file.filename().string() + " and " + parts[i].file.filename().string());
  if (parts.size() > opt.max_parts)
    throw InputError(in.settings_dir.string() + ": too many parts (limit " + std::to_string(opt.max_parts) + ", got " +
                     std::to_string(parts.size()) + ")");
  return parts;
}

// ---- phase 4: per-part validation (and repair) ----

/// How the loader repairs meshes (metres); absent when repair is off.
using Repair = std::optional<RepairOptions>;

struct Loaded {
  std::optional<Part> part;
  std::vector<std::string> warnings;
  std::string error;
};

/// Connected components of the mesh by shared vertices (cheap; CGAL is asked only when there are several).
std::size_t component_count(const TriMesh& mesh) {
  boost::disjoint_sets_with_storage<> sets(mesh.vertices.size());
  for (const auto& f : mesh.faces) sets.union_set(f[0], f[1]), sets.union_set(f[0], f[2]);
  std::vector<char> used(mesh.vertices.size(), 0), root(mesh.vertices.size(), 0);
  for (const auto& f : mesh.faces) used[f[0]] = 1;
  std::size_t n = 0;
  for (std::size_t v = 0; v < used.size(); ++v)
    if (used[v] && !root[sets.find_set(v)]) root[sets.find_set(v)] = 1, ++n;
  return n;
}

Loaded load_part(const PartInput& in, double metres_per_unit, LengthUnit unit, const LoadOptions& opt,
                 const Repair& repair) {
  Loaded out;
  const std::string where = in.file.string() + ": part '" + in.id + "'";
  try {
    TriMesh mesh = in.mesh ? *in.mesh : read_mesh_file(in.file, metres_per_unit);
    if (mesh.vertices.empty() || mesh.faces.empty())
      throw InputError(where + ": empty mesh (expected triangles, got " + std::to_string(mesh.vertices.size()) +
                       " vertices and " + std::to_string(mesh.faces.size()) + " triangles)");
    for (std::size_t i = 0; i < mesh.vertices.size(); ++i)
      if (!mesh.vertices[i].allFinite())
        throw InputError(where + ": vertex " + std::to_string(i) + " has a non-finite coordinate (NaN or Inf)");
    // Size before topology: one wild coordinate (1e30) makes slivers that are dropped as degenerate, and the part
    // would be refused as "not closed" instead of for its size.
    Aabb box;
    for (const auto& f : mesh.faces)
      for (int v : f) box.extend(mesh.vertices[static_cast<std::size_t>(v)]);
    const double extent = box.extent().maxCoeff();
    if (extent < opt.min_size_m || extent > opt.max_size_m) {
      std::ostringstream msg;
      if (in.file_unit.empty())
        msg << where << ": implausible size for unit " << unit_name(unit) << ": the part is "
            << extent / metres_per_unit << " " << unit_name(unit) << " (" << extent << " m) across, expected "
            << opt.min_size_m << " m to " << opt.max_size_m << " m; is the unit right? (set \"unit\" in assembly.json "
            << "or pass --unit)";
      else
        msg << where << ": implausible size: the part is " << extent << " m across (the STEP file declares "
            << in.file_unit << "), expected " << opt.min_size_m << " m to " << opt.max_size_m << " m";
      throw InputError(msg.str());
    }
    merge_duplicate_vertices(mesh);
    std::optional<RepairReport> repaired;
    if (repair) {
      RepairOutcome r = repair_mesh(mesh, *repair);
      if (!r.remaining.empty())
        throw InputError(where + ": repair could not make the mesh closed: " + r.remaining +
                         (r.report.changed() ? " (repaired so far: " + r.report.summary() + ")" : ""));
      mesh = std::move(r.mesh);
      repaired = r.report;
    }
    const std::size_t total = mesh.faces.size();
    const std::size_t degenerate = remove_degenerate_faces(mesh);
    if (mesh.faces.empty())
      throw InputError(where + ": all " + std::to_string(total) + " faces are degenerate (zero area)");
    if (degenerate)
      out.warnings.push_back(where + ": removed " + std::to_string(degenerate) + " degenerate faces of " +
                             std::to_string(total));
    const Topology topo = compute_topology(mesh);
    if (!topo.closed()) {
      std::ostringstream msg;
      msg << where << ": mesh is not closed after merging duplicate vertices (expected every edge shared by two "
          << "consistently oriented faces; got " << topo.boundary_edges << " boundary edges, "
          << topo.non_manifold_edges << " non-manifold edges, " << topo.inconsistent_edges
          << " edges with flipped neighbours)";
      // The strict load stays strict, but says when --repair would get through (it tries, on this error only).
      if (!repair) {
        const RepairOutcome trial = repair_mesh(mesh, opt.repair_options);
        if (trial.remaining.empty())
          msg << "; --repair (or \"repair\": true in assembly.json) would close it: " << trial.report.summary();
      }
      throw InputError(msg.str());
    }
    MeshStats stats = compute_stats(mesh);
    if (stats.volume < 0) {
      flip_faces(mesh);
      stats = compute_stats(mesh);
      out.warnings.push_back(where + ": faces were oriented inwards (negative volume); flipped");
    }
    if (!repair && component_count(mesh) > 1 && components_overlap(mesh))
      out.warnings.push_back(where +
                             ": the mesh holds closed pieces that overlap or touch (its volume counts the "
                             "overlap twice); --repair unites them");
    Part p;
    p.id = in.id;
    p.file = in.file;
    p.object = in.object;
    p.file_unit = in.file_unit;
    p.bvh = build_bvh(mesh);
    p.mesh = std::move(mesh);
    p.stats = stats;
    p.repair = repaired;
    out.part = std::move(p);
  } catch (const InputError& e) {
    out.error = e.what();
  }
  return out;
}

std::vector<Loaded> validate_parts(const std::vector<PartInput>& inputs, double metres_per_unit, LengthUnit unit,
                                   const LoadOptions& opt, const Repair& repair, Executor& executor,
                                   const CancelToken& cancel) {
  std::vector<Loaded> loaded(inputs.size());
  executor.parallel_for(inputs.size(), [&](std::size_t i) {
    if (cancel.cancelled()) return;
    loaded[i] = load_part(inputs[i], metres_per_unit, unit, opt, repair);
  });
  cancel.throw_if_cancelled();
  return loaded;
}

// ---- phase 5: the assembly as a whole ----

/// The assembly of the validated parts, with the settings in SI; throws naming every failing part, then for limits
/// over the whole assembly, then for settings that name parts which do not exist.
Assembly assemble(const fs::path& path, const Settings& settings, std::vector<Loaded>& loaded,
                  const LoadOptions& options) {
  const LengthUnit unit = *settings.unit;
  const double scale = metres_per(unit);
  Assembly a;
  a.dir = path;
  a.unit = unit;
  a.unit_source = settings.unit_source;
  a.base_part = settings.base_part;
  if (settings.contact_eps) a.contact_eps_m = *settings.contact_eps * scale;
  a.extra_precedence = settings.precedence;
  a.directions = settings.directions;
  a.warnings = settings.warnings;
  a.stage_options = settings.stage_options;
  for (const auto& [stage, values] : options.stage_options.items())
    for (const auto& [key, value] : values.items()) a.stage_options[stage][key] = value;
  std::vector<std::string> errors;
  for (auto& l : loaded) {
    if (!l.error.empty()) errors.push_back(l.error);
    a.warnings.insert(a.warnings.end(), l.warnings.begin(), l.warnings.end());
    if (l.part) a.parts.push_back(std::move(*l.part));
  }
  if (!errors.empty()) {
    // One line, every failing part named: a user fixes them all in one round.
    std::string msg = errors.size() == 1 ? errors[0] : std::to_string(errors.size()) + " parts failed to load: ";
    if (errors.size() > 1)
      for (std::size_t k = 0; k < errors.size(); ++k) msg += (k ? "; " : "") + errors[k];
    throw InputError(msg);
  }
  if (a.triangle_count() > options.max_triangles)
    throw InputError(path.string() + ": too many triangles (limit " + std::to_string(options.max_triangles) + ", got " +
                     std::to_string(a.triangle_count()) + ")");
  Aabb all;
  for (const auto& p : a.parts) all.extend(p.stats.aabb.min), all.extend(p.stats.aabb.max);
  if (all.extent().maxCoeff() > options.max_size_m) {
    std::ostringstream msg;
    msg << path.string() << ": implausible assembly size for unit " << unit_name(unit) << ": "
        << all.extent().maxCoeff() << " m across, expected at most " << options.max_size_m << " m; is the unit right?";
    throw InputError(msg.str());
  }
  auto check_id = [&](const std::string& id, const std::string& what) {
    if (!a.find(id)) throw InputError(path.string() + ": " + what + " names part '" + id + "', which has no mesh file");
  };
  if (a.base_part) check_id(*a.base_part, "assembly.json 'base_part'");
  for (const auto& [x, y] : a.extra_precedence) check_id(x, "'precedence'"), check_id(y, "'precedence'");
  for (const auto& entry : a.directions) check_id(entry.first, "assembly.json 'directions'");
  return a;
}

// ---- phase 6: contacts and interpenetration ----

/// CAD contact (coplanar faces, press fits of hundredths of a millimetre) is normal; deeper interpenetration than
/// `tol` is an error. The measured depth of every touching pair is kept as that pair's initial-contact allowance.
void measure_contacts(Assembly& a, double tol, Executor& executor, const CancelToken& cancel) {
  const double margin = std::max(tol, a.contact_eps_m);
  std::vector<std::pair<std::size_t, std::size_t>> pairs;
  for (std::size_t i = 0; i < a.parts.size(); ++i)
    for (std::size_t j = i + 1; j < a.parts.size(); ++j)
      if (a.parts[i].stats.aabb.overlaps(a.parts[j].stats.aabb, margin)) pairs.emplace_back(i, j);
  std::vector<char> needed(a.parts.size(), 0);
  for (const auto& [i, j] : pairs) needed[i] = needed[j] = 1;
  std::vector<std::unique_ptr<SolidQuery>> solids(a.parts.size());
  executor.parallel_for(a.parts.size(), [&](std::size_t i) {
    if (needed[i] && !cancel.cancelled()) solids[i] = std::make_unique<SolidQuery>(a.parts[i].mesh);
  });
  cancel.throw_if_cancelled();
  const double spacing = std::max(4.0 * tol, 1e-4);
  std::vector<double> depth(pairs.size(), 0.0);
  executor.parallel_for(pairs.size(), [&](std::size_t k) {
    if (cancel.cancelled()) return;
    const auto [i, j] = pairs[k];
    const Part &pi = a.parts[i], &pj = a.parts[j];
    depth[k] = std::max(penetration_depth(pi.mesh, *pi.bvh, pj.mesh, *pj.bvh, *solids[j], spacing),
                        penetration_depth(pj.mesh, *pj.bvh, pi.mesh, *pi.bvh, *solids[i], spacing));
  });
  cancel.throw_if_cancelled();
  std::vector<std::string> deep;
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    const Part &pi = a.parts[pairs[k].first], &pj = a.parts[pairs[k].second];
    a.contacts.push_back({pi.id, pj.id, depth[k]});
    if (depth[k] > tol)
      deep.push_back("parts '" + pi.id + "' (" + pi.file.filename().string() + ") and '" + pj.id + "' (" +
                     pj.file.filename().string() + ") interpenetrate by " + mm(depth[k]) + " (tolerance " + mm(tol) +
                     ")");
  }
  if (!deep.empty()) {
    std::string msg = a.dir.string() + ": " + deep[0];
    for (std::size_t k = 1; k < deep.size(); ++k) msg += "; " + deep[k];
    throw InputError(msg);
  }
}

}  // namespace

Assembly load_assembly(const fs::path& path, const LoadOptions& options, Executor& executor,
                       const CancelToken& cancel) {
  const auto t_start = std::chrono::steady_clock::now();
  std::error_code ec;
  if (!fs::exists(path, ec)) throw InputError(path.string() + ": assembly folder does not exist");
  const fs::path settings_dir = fs::is_directory(path, ec) || !is_step_file(path) ? path : path.parent_path();
  Settings settings = read_assembly_settings(settings_dir.empty() ? fs::path(".") : settings_dir, options);
  const Input input = list_part_files(path, options);
  resolve_unit(settings, input.files, options);
  const LengthUnit unit = *settings.unit;
  const double scale = metres_per(unit);

  LoadOptions opt = options;
  opt.split_objects = options.split_objects || settings.split_objects;
  if (settings.linear_deflection) opt.step.linear_deflection_m = *settings.linear_deflection * scale;
  if (settings.angular_deflection) opt.step.angular_deflection_rad = *settings.angular_deflection;
  if (settings.repair_tolerance) opt.repair_options.merge_tolerance_m = *settings.repair_tolerance * scale;
  if (settings.repair_max_hole) opt.repair_options.max_hole_m = *settings.repair_max_hole * scale;
  settings.split_objects = opt.split_objects;
  const Repair repair = options.repair || settings.repair ? Repair(opt.repair_options) : std::nullopt;

  const std::vector<PartInput> inputs = read_parts(input, scale, opt, settings, executor, cancel);
  std::vector<Loaded> loaded = validate_parts(inputs, scale, unit, opt, repair, executor, cancel);
  Assembly a = assemble(path, settings, loaded, opt);
  a.repair = repair.has_value();
  if (std::any_of(input.files.begin(), input.files.end(), [](const fs::path& f) { return is_step_file(f); }))
    a.step = opt.step;
  a.timings.emplace_back("read_validate_bvh", seconds_since(t_start));

  const auto t_pen = std::chrono::steady_clock::now();
  measure_contacts(a, settings.max_penetration ? *settings.max_penetration * scale : options.max_penetration_m,
                   executor, cancel);
  a.timings.emplace_back("interpenetration", seconds_since(t_pen));
  return a;
}

}  // namespace tandem::planner
