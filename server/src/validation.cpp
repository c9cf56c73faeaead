#include "validation.h"

#include <algorithm>
#include <set>

#include "tandem/idl/sha256.h"
#include "tandem/planner/assembly.h"
#include "tandem/planner/error.h"
#include "tandem/planner/pipeline.h"
#include "tandem/planner/workcell.h"

namespace tandem::server {
namespace {

bool valid_part_name(const std::string& n) {
  if (n.empty() || n.size() > 128 || n.front() == '.') return false;
  return std::all_of(n.begin(), n.end(), [](unsigned char c) {
    return std::isalnum(c) || c == '_' || c == '-' || c == '.';
  });
}

std::string join(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : ", ") + x;
  return s;
}

}  // namespace

std::string job_id_for(const std::string& request_id) {
  return "j-" + idl::sha256_hex(request_id.data(), request_id.size()).substr(0, 16);
}

std::string validate_request(const idl::JobRequest& r, const RequestLimits& limits) {
  if (r.request_id().empty()) return "request_id is empty: every request needs a client-made unique id";
  if (r.request_id().size() > limits.max_id_chars || r.client_id().size() > limits.max_id_chars)
    return "request_id / client_id longer than " + std::to_string(limits.max_id_chars) + " characters";
  if (r.parts().empty()) return "request has no parts: expected at least one mesh";
  if (r.parts().size() > limits.max_parts)
    return "request has " + std::to_string(r.parts().size()) + " parts, the limit is " +
           std::to_string(limits.max_parts);
  std::vector<std::string> formats;
  for (const auto& e : planner::mesh_extensions()) formats.push_back(e.substr(1));
  std::set<std::string> names;
  std::uint64_t total = 0;
  for (const auto& p : r.parts()) {
    const std::string where = "part '" + p.name() + "'";
    if (!valid_part_name(p.name()))
      return where + ": invalid part name, expected 1-128 characters of A-Z a-z 0-9 _ - . not starting with '.'";
    if (!names.insert(p.name()).second) return where + ": the name appears twice";
    if (std::find(formats.begin(), formats.end(), p.format()) == formats.end())
      return where + ": unsupported format '" + p.format() + "', expected one of " + join(formats);
    if (p.declared_size() > limits.max_part_bytes)
      return where + ": declared size " + std::to_string(p.declared_size()) + " bytes exceeds the limit of " +
             std::to_string(limits.max_part_bytes) + " bytes per part";
    if (p.declared_size() != p.data().size())
      return where + ": declared size " + std::to_string(p.declared_size()) + " bytes but " +
             std::to_string(p.data().size()) + " bytes received";
    if (p.data().empty()) return where + ": the mesh is empty (0 bytes)";
    total += p.data().size();
  }
  if (total > limits.max_request_bytes)
    return "request holds " + std::to_string(total) + " mesh bytes, the limit is " +
           std::to_string(limits.max_request_bytes);
  try {
    if (!r.unit().empty()) planner::parse_unit(r.unit(), "unit");
    if (!r.stages().empty()) planner::parse_stages(r.stages());
  } catch (const planner::InputError& e) {
    return e.what();
  }
  // Only named workcells: a file path would name a file on the client's machine, not the daemon's.
  const auto known = planner::known_workcells();
  if (std::find(known.begin(), known.end(), r.workcell()) == known.end())
    return "unknown workcell '" + r.workcell() + "', expected one of " + join(known);
  if (r.assembly_json().size() > (1u << 20) || r.config_json().size() > (1u << 20))
    return "assembly.json / config.json larger than 1 MiB";
  return "";
}

}  // namespace tandem::server
