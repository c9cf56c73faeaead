# tandem::planner — geometry core, robot model and the planning stages (no DDS, no threads of its own).
add_library(tandem_planner
  src/error.cpp
  src/format.cpp
  src/executor.cpp
  src/paths.cpp
  src/json.cpp
  src/geometry/mesh.cpp
  src/geometry/solid.cpp
  src/geometry/penetration.cpp
  src/geometry/mesh_check.cpp
  src/geometry/mesh_io.cpp
  src/geometry/step_io.cpp
  src/geometry/repair.cpp
  src/geometry/repair_union.cpp
  src/geometry/repair_report.cpp
  src/geometry/assembly.cpp
  src/geometry/examples.cpp
  src/robot/robot.cpp
  src/robot/builtin_panda.cpp
  src/robot/ik.cpp
  src/robot/gripper.cpp
  src/robot/workcell.cpp
  src/collision/bodies.cpp
  src/precedence/probes.cpp
  src/precedence/sweep.cpp
  src/precedence/directions.cpp
  src/precedence/planner.cpp
  src/precedence/output.cpp
  src/grasps/candidates.cpp
  src/grasps/checker.cpp
  src/grasps/pairs.cpp
  src/grasps/planner.cpp
  src/grasps/output.cpp
  src/sequence/model.cpp
  src/sequence/search.cpp
  src/sequence/baseline.cpp
  src/sequence/explain.cpp
  src/sequence/planner.cpp
  src/sequence/output.cpp
  src/motion/timing.cpp
  src/motion/scene.cpp
  src/motion/scene_check.cpp
  src/motion/script.cpp
  src/motion/query.cpp
  src/motion/planner.cpp
  src/motion/output.cpp
)
add_library(tandem::planner ALIAS tandem_planner)
target_include_directories(tandem_planner PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
# Folders compiled into paths.cpp alone, so a checkout at another path recompiles one file, not the library.
set_source_files_properties(src/paths.cpp PROPERTIES COMPILE_DEFINITIONS
  "TANDEM_DATA_DIR=\"${CMAKE_CURRENT_SOURCE_DIR}/data\";TANDEM_ASSETS_DEFAULT=\"${TANDEM_ASSETS_DEFAULT}\"")
target_link_libraries(tandem_planner
  PUBLIC Eigen3::Eigen fcl nlohmann_json::nlohmann_json
  PRIVATE assimp::assimp urdfdom::urdfdom_model CGAL::CGAL TBB::tbb ${OMPL_LIBRARIES} TKXDESTEP TKXCAF TKMesh)
# OpenCASCADE headers are seen by step_io.cpp alone (they are heavy, and its API stays behind readers.h). They use
# std::iterator, deprecated in C++17.
set_source_files_properties(src/geometry/step_io.cpp PROPERTIES INCLUDE_DIRECTORIES "${OpenCASCADE_INCLUDE_DIR}"
  COMPILE_OPTIONS "-Wno-deprecated-declarations")
# OMPL has no imported target; its headers are needed by motion/query.cpp only.
# Only its own folder: OMPL_INCLUDE_DIRS also lists /usr/include, which breaks the C++ headers' #include_next.
set_source_files_properties(src/motion/query.cpp PROPERTIES INCLUDE_DIRECTORIES "${OMPL_INCLUDE_DIR}")
# CGAL templates are slow to compile: they stay in geometry/solid.cpp, repair.cpp and repair_union.cpp.
