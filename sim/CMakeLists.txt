# tandem::sim — Simbody models of the arms and parts: trajectory verification (computed-torque tracking, torque and
# velocity limits, a hook for the collision re-check), sub-assembly stability with compliant contact, and the
# verification.json document.
add_library(tandem_sim
  src/arm_model.cpp
  src/distance_field.cpp
  src/insertion_env.cpp
  src/insertion_task.cpp
  src/mass.cpp
  src/rigid_contact.cpp
  src/sdf.cpp
  src/simbody_arm.cpp
  src/stability.cpp
  src/tracking.cpp
  src/trajectory.cpp
  src/verification.cpp
  src/verify.cpp
)
add_library(tandem::sim ALIAS tandem_sim)
target_include_directories(tandem_sim PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_include_directories(tandem_sim SYSTEM PRIVATE ${Simbody_INCLUDE_DIR})
target_link_libraries(tandem_sim PUBLIC tandem::planner nlohmann_json::nlohmann_json PRIVATE ${Simbody_LIBRARIES})
