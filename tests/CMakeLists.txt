# Unit and integration tests (GoogleTest). Tests that need ../shared/assets call GTEST_SKIP() with the reason when
# the folder is absent; ctest reports them as skipped, never as passed.
function(tandem_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE tandem::planner GTest::gtest_main GTest::gmock)
  target_compile_definitions(${name} PRIVATE TANDEM_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")
  gtest_discover_tests(${name}
    DISCOVERY_TIMEOUT 60
    PROPERTIES SKIP_REGULAR_EXPRESSION "\\[  SKIPPED \\]")
endfunction()

tandem_test(test_mesh test_mesh.cpp)
tandem_test(test_assembly test_assembly.cpp)
target_link_libraries(test_assembly PRIVATE tandem::fixture)
tandem_test(test_examples test_examples.cpp)
target_link_libraries(test_examples PRIVATE tandem::fixture)
tandem_test(test_kinematics test_kinematics.cpp)
tandem_test(test_ik test_ik.cpp)
tandem_test(test_gripper_workcell test_gripper_workcell.cpp)
tandem_test(test_cli test_cli.cpp)
add_dependencies(test_cli tandem)
tandem_test(test_precedence test_precedence.cpp)
target_link_libraries(test_precedence PRIVATE tandem::fixture)
add_dependencies(test_precedence tandem)
tandem_test(test_grasps test_grasps.cpp)
tandem_test(test_pipeline test_pipeline.cpp)
target_link_libraries(test_pipeline PRIVATE tandem::fixture)
tandem_test(test_sim test_sim.cpp)
target_link_libraries(test_sim PRIVATE tandem::sim)
tandem_test(test_service test_service.cpp)
target_link_libraries(test_service PRIVATE tandem::client SQLite::SQLite3)
add_dependencies(test_service tandem tandemd)
tandem_test(test_security test_security.cpp)
target_link_libraries(test_security PRIVATE tandem::client SQLite::SQLite3)
target_compile_definitions(test_security PRIVATE TANDEM_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
add_dependencies(test_security tandem tandemd)

# Docker does not run on CI machines: check the docker files against the tree instead (see docker/check.sh).
add_test(NAME docker_files COMMAND bash ${CMAKE_SOURCE_DIR}/docker/check.sh ${CMAKE_RUNTIME_OUTPUT_DIRECTORY})
