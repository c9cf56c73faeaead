#pragma once
// The one JSON codec of the stage documents: points, joint vectors, poses, statuses, the format-version check, the
// known-part check and the wrapping of parse errors. Every reader names its document ("grasps checkpoint") in its
// errors, and every value read back is bit-identical to the one written (nlohmann writes the shortest decimal that
// round-trips a double), so a checkpoint reproduces its stage exactly.
#include <Eigen/Geometry>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <type_traits>

#include "tandem/planner/error.h"
#include "tandem/planner/geometry/assembly.h"
#include "tandem/planner/status.h"

namespace tandem::planner::codec {

/// [x, y, z].
nlohmann::json point(const Eigen::Vector3d& p);
/// Reads [x, y, z]; throws InputError naming `what` and what it got.
Eigen::Vector3d point_from(const nlohmann::json& j, const std::string& what);

/// A joint vector (rad) as an array.
nlohmann::json vector(const Eigen::VectorXd& v);
Eigen::VectorXd vector_from(const nlohmann::json& j, const std::string& what);

/// {position [x, y, z] (m), quaternion_wxyz [w, x, y, z], rotation [[row], [row], [row]]}. The quaternion is for
/// readers; the rotation matrix makes the pose read back exactly (a quaternion round trip changes the last bits).
nlohmann::json pose(const Eigen::Isometry3d& t);
/// Reads a pose; uses `rotation` when present, else the normalised quaternion.
Eigen::Isometry3d pose_from(const nlohmann::json& j, const std::string& what);

/// The status word of a document.
Status status_from(const nlohmann::json& j, const std::string& what);

/// Throws FormatError("<what>: expected format <format>, got <...>") unless doc is an object with that format.
void check_format(const nlohmann::json& doc, const std::string& format, const std::string& what);

/// The part id `j` holds, after checking that the assembly has it: "<what>: <where> names part 'x', which is not
/// in the assembly" otherwise.
std::string known_part(const Assembly& assembly, const nlohmann::json& j, const std::string& what,
                       const std::string& where);

/// The JSON document in `file`, or InputError "<what> <file>: cannot open the file for reading" / "...: not valid
/// JSON (...)" — a number beyond a double's range (1e999) included. `what` ("workcell file") may be empty.
nlohmann::json read_json_file(const std::filesystem::path& file, const std::string& what = "");

/// Runs `read` and turns JSON type and key errors into InputError("<what>: malformed document (...)").
template <class F>
auto read_document(const std::string& what, F&& read) -> decltype(read()) {
  try {
    return read();
  } catch (const nlohmann::json::exception& e) {
    throw InputError(what + ": malformed document (" + e.what() + ")");
  }
}

}  // namespace tandem::planner::codec
