#include "tandem/planner/assembly.h"

#include <nlohmann/json.hpp>

#include <array>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>

#include "tandem/planner/error.h"
#include "tandem/planner/geometry.h"

namespace tandem::planner {
namespace fs = std::filesystem;
using Json = nlohmann::json;

double metres_per(LengthUnit unit) {
  switch (unit) {
    case LengthUnit::Millimetre: return 1e-3;
    case LengthUnit::Centimetre: return 1e-2;
    case LengthUnit::Metre: return 1.0;
  }
  return 1.0;
}

const char* unit_name(LengthUnit unit) {
  switch (unit) {
    case LengthUnit::Millimetre: return "mm";
    case LengthUnit::Centimetre: return "cm";
    case LengthUnit::Metre: return "m";
  }
  return "?";
}

LengthUnit parse_unit(const std::string& text, const std::string& where) {
  if (text == "mm") return LengthUnit::Millimetre;
  if (text == "cm") return LengthUnit::Centimetre;
  if (text == "m") return LengthUnit::Metre;
  throw InputError(where + ": unknown unit '" + text + "', expected one of mm, cm, m");
}

const std::vector<std::string>& mesh_extensions() {
  static const std::vector<std::string> ext{".obj", ".stl", ".ply", ".off", ".gltf", ".glb", ".3mf"};
  return ext;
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

Json read_json(const fs::path& file) {
  std::ifstream in(file);
  if (!in) throw InputError(file.string() + ": cannot open the file for reading");
  try {
    return Json::parse(in);
  } catch (const Json::parse_error& e) {
    throw InputError(file.string() + ": not valid JSON (" + e.what() + ")");
  }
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

struct Settings {
  std::optional<LengthUnit> unit;
  std::string unit_source;
  std::optional<std::string> base_part;
  std::optional<double> contact_eps;  // in the declared unit
  std::optional<double> max_penetration;  // in the declared unit
  std::vector<std::pair<std::string, std::string>> precedence;
  std::map<std::string, std::vector<Eigen::Vector3d>> directions;
  std::vector<std::string> warnings;
};

void read_settings(const fs::path& file, bool fabrica, Settings& s) {
  const Json j = read_json(file);
  if (!j.is_object()) throw InputError(file.string() + ": expected a JSON object, got " + std::string(j.type_name()));
  static const std::vector<std::string> known_assembly{"unit", "base_part", "contact_eps", "precedence",
                                                       "max_penetration", "format", "name",
                                                       "description", "directions"};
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
    if (auto m = field<double>(j, "max_penetration", file, "a number (length in the assembly unit)"))
      s.max_penetration = *m;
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

struct Loaded {
  std::optional<Part> part;
  std::vector<std::string> warnings;
  std::string error;
};

Loaded load_part(const fs::path& file, const std::string& id, double metres_per_unit, LengthUnit unit,
                 const LoadOptions& opt) {
  Loaded out;
  const std::string where = file.string() + ": part '" + id + "'";
  try {
    TriMesh mesh = read_mesh_file(file, metres_per_unit);
    if (mesh.vertices.empty() || mesh.faces.empty())
      throw InputError(where + ": empty mesh (expected triangles, got " + std::to_string(mesh.vertices.size()) +
                       " vertices and " + std::to_string(mesh.faces.size()) + " triangles)");
    for (std::size_t i = 0; i < mesh.vertices.size(); ++i)
      if (!mesh.vertices[i].allFinite())
        throw InputError(where + ": vertex " + std::to_string(i) + " has a non-finite coordinate (NaN or Inf)");
    merge_duplicate_vertices(mesh);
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
      throw InputError(msg.str());
    }
    MeshStats stats = compute_stats(mesh);
    if (stats.volume < 0) {
      flip_faces(mesh);
      stats = compute_stats(mesh);
      out.warnings.push_back(where + ": faces were oriented inwards (negative volume); flipped");
    }
    const double extent = stats.aabb.extent().maxCoeff();
    if (extent < opt.min_size_m || extent > opt.max_size_m) {
      std::ostringstream msg;
      msg << where << ": implausible size for unit " << unit_name(unit) << ": the part is " << extent / metres_per_unit
          << " " << unit_name(unit) << " (" << extent << " m) across, expected " << opt.min_size_m << " m to "
          << opt.max_size_m << " m; is the unit right? (set \"unit\" in assembly.json or pass --unit)";
      throw InputError(msg.str());
    }
    Part p;
    p.id = id;
    p.file = file;
    p.bvh = build_bvh(mesh);
    p.mesh = std::move(mesh);
    p.stats = stats;
    out.part = std::move(p);
  } catch (const InputError& e) {
    out.error = e.what();
  }
  return out;
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

Assembly load_assembly(const fs::path& dir, const LoadOptions& options, Executor& executor,
                       const CancelToken& cancel) {
  const auto t_start = std::chrono::steady_clock::now();
  std::error_code ec;
  if (!fs::exists(dir, ec)) throw InputError(dir.string() + ": assembly folder does not exist");
  if (!fs::is_directory(dir, ec)) throw InputError(dir.string() + ": expected an assembly folder, got a file");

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
  if (!settings.unit) {
    settings.unit = LengthUnit::Centimetre;
    settings.unit_source = "default";
    settings.warnings.push_back("no unit declared (assembly.json \"unit\" or --unit): assuming cm, the Fabrica "
                                "convention");
  }
  const LengthUnit unit = *settings.unit;
  const double scale = metres_per(unit);

  // One mesh file per part; the part id is the file stem.
  std::map<std::string, fs::path> files;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    if (!entry.is_regular_file()) continue;
    const std::string ext = lower(entry.path().extension().string());
    if (std::find(mesh_extensions().begin(), mesh_extensions().end(), ext) == mesh_extensions().end()) continue;
    const std::string id = entry.path().stem().string();
    auto [it, inserted] = files.emplace(id, entry.path());
    if (!inserted) {
      std::string a = it->second.filename().string(), b = entry.path().filename().string();
      if (b < a) std::swap(a, b);
      throw InputError(dir.string() + ": duplicate part id '" + id + "': files " + a + " and " + b +
                       " have the same stem");
    }
  }
  if (ec) throw InputError(dir.string() + ": cannot list the folder (" + ec.message() + ")");
  if (files.empty()) {
    std::string list;
    for (const auto& e : mesh_extensions()) list += " " + e;
    throw InputError(dir.string() + ": no mesh files (expected one file per part, one of" + list + ")");
  }
  if (files.size() > options.max_parts)
    throw InputError(dir.string() + ": too many parts (limit " + std::to_string(options.max_parts) + ", got " +
                     std::to_string(files.size()) + ")");

  std::vector<std::pair<std::string, fs::path>> order(files.begin(), files.end());
  std::vector<Loaded> loaded(order.size());
  executor.parallel_for(order.size(), [&](std::size_t i) {
    if (cancel.cancelled()) return;
    loaded[i] = load_part(order[i].second, order[i].first, scale, unit, options);
  });
  cancel.throw_if_cancelled();

  Assembly a;
  a.dir = dir;
  a.unit = unit;
  a.unit_source = settings.unit_source;
  a.base_part = settings.base_part;
  if (settings.contact_eps) a.contact_eps_m = *settings.contact_eps * scale;
  a.extra_precedence = settings.precedence;
  a.directions = settings.directions;
  a.warnings = settings.warnings;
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
    throw InputError(dir.string() + ": too many triangles (limit " + std::to_string(options.max_triangles) +
                     ", got " + std::to_string(a.triangle_count()) + ")");
  Aabb all;
  for (const auto& p : a.parts) all.extend(p.stats.aabb.min), all.extend(p.stats.aabb.max);
  if (all.extent().maxCoeff() > options.max_size_m) {
    std::ostringstream msg;
    msg << dir.string() << ": implausible assembly size for unit " << unit_name(unit) << ": "
        << all.extent().maxCoeff() << " m across, expected at most " << options.max_size_m << " m; is the unit right?";
    throw InputError(msg.str());
  }
  auto check_id = [&](const std::string& id, const std::string& what) {
    if (!a.find(id)) throw InputError(dir.string() + ": " + what + " names part '" + id + "', which has no mesh file");
  };
  if (a.base_part) check_id(*a.base_part, "assembly.json 'base_part'");
  for (const auto& [x, y] : a.extra_precedence) check_id(x, "'precedence'"), check_id(y, "'precedence'");
  for (const auto& entry : a.directions) check_id(entry.first, "assembly.json 'directions'");
  a.timings.emplace_back("read_validate_bvh", seconds_since(t_start));

  // Interpenetration: CAD contact (coplanar faces, press fits of hundredths of a millimetre) is normal; deeper is an
  // error. The measured depth of every touching pair is kept as that pair's initial-contact allowance.
  const auto t_pen = std::chrono::steady_clock::now();
  const double tol = settings.max_penetration ? *settings.max_penetration * scale : options.max_penetration_m;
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
    std::string msg = dir.string() + ": " + deep[0];
    for (std::size_t k = 1; k < deep.size(); ++k) msg += "; " + deep[k];
    throw InputError(msg);
  }
  a.timings.emplace_back("interpenetration", seconds_since(t_pen));
  return a;
}

}  // namespace tandem::planner
