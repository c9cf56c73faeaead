# tandem::planner — geometry core, robot model and the planning stages (no DDS, no threads of its own).
add_library(tandem_planner
  src/executor.cpp
  src/paths.cpp
  src/mesh.cpp
  src/geometry_cgal.cpp
  src/penetration.cpp
  src/mesh_io.cpp
  src/assembly.cpp
  src/examples.cpp
  src/pipeline.cpp
  src/precedence/probes.cpp
  src/precedence/sweep.cpp
  src/precedence/directions.cpp
  src/precedence/planner.cpp
  src/precedence/output.cpp
  src/robot.cpp
  src/builtin_panda.cpp
  src/ik.cpp
  src/gripper.cpp
  src/workcell.cpp
  src/grasps/bodies.cpp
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
)
add_library(tandem::planner ALIAS tandem_planner)
target_include_directories(tandem_planner PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_compile_definitions(tandem_planner
  PUBLIC TANDEM_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
         TANDEM_ASSETS_DEFAULT="${TANDEM_ASSETS_DEFAULT}"
         TANDEM_VERSION="${PROJECT_VERSION}")
target_link_libraries(tandem_planner
  PUBLIC Eigen3::Eigen fcl nlohmann_json::nlohmann_json
  PRIVATE assimp::assimp Ceres::ceres urdfdom::urdfdom_model CGAL::CGAL TBB::tbb)
# CGAL templates are slow to compile: they stay in geometry_cgal.cpp alone.
