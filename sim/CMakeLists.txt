# tandem::sim — Simbody models of the arms; trajectory verification arrives with the verify issue.
add_library(tandem_sim
  src/arm_model.cpp
)
add_library(tandem::sim ALIAS tandem_sim)
target_include_directories(tandem_sim PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_include_directories(tandem_sim SYSTEM PRIVATE ${Simbody_INCLUDE_DIR})
target_link_libraries(tandem_sim PUBLIC tandem::planner PRIVATE ${Simbody_LIBRARIES})
