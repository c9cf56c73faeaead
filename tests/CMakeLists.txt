# Unit and integration tests (GoogleTest). Tests that need ../shared/assets call GTEST_SKIP() with the reason when
# the folder is absent; ctest reports them as skipped, never as passed.
# tandem_test(name source... [PROPERTIES prop value ...]): the properties go to every test ctest discovers in it.
function(tandem_test name)
  cmake_parse_arguments(T "" "" "PROPERTIES" ${ARGN})
  add_executable(${name} ${T_UNPARSED_ARGUMENTS})
  target_link_libraries(${name} PRIVATE tandem::planner GTest::gtest_main GTest::gmock)
  target_compile_definitions(${name} PRIVATE TANDEM_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")
  gtest_discover_tests(${name}
    DISCOVERY_TIMEOUT 60
    PROPERTIES SKIP_REGULAR_EXPRESSION "\\[  SKIPPED \\]" ${T_PROPERTIES})
endfunction()

tandem_test(test_mesh test_mesh.cpp)
tandem_test(test_assembly test_assembly.cpp)
target_link_libraries(test_assembly PRIVATE tandem::fixture)
tandem_test(test_examples test_examples.cpp)
target_link_libraries(test_examples PRIVATE tandem::fixture)
add_dependencies(test_examples tandem)
tandem_test(test_kinematics test_kinematics.cpp)
tandem_test(test_ik test_ik.cpp)
tandem_test(test_gripper_workcell test_gripper_workcell.cpp)
tandem_test(test_collision test_collision.cpp)
tandem_test(test_cli test_cli.cpp)
add_dependencies(test_cli tandem)
tandem_test(test_precedence test_precedence.cpp)
target_link_libraries(test_precedence PRIVATE tandem::pipeline)
add_dependencies(test_precedence tandem)
tandem_test(test_grasps test_grasps.cpp)
target_link_libraries(test_grasps PRIVATE tandem::pipeline)
tandem_test(test_sequence test_sequence.cpp)
target_link_libraries(test_sequence PRIVATE tandem::pipeline)
tandem_test(test_timing test_timing.cpp)
tandem_test(test_motion test_motion.cpp)
target_link_libraries(test_motion PRIVATE tandem::pipeline)
tandem_test(test_pipeline test_pipeline.cpp mock_stage.cpp)
target_link_libraries(test_pipeline PRIVATE tandem::pipeline)
tandem_test(test_fixture test_fixture.cpp)
target_link_libraries(test_fixture PRIVATE tandem::pipeline CGAL::CGAL)
tandem_test(test_sim test_sim.cpp)
target_link_libraries(test_sim PRIVATE tandem::sim)
tandem_test(test_stability test_stability.cpp)
target_link_libraries(test_stability PRIVATE tandem::sim)
tandem_test(test_verify test_verify.cpp)
target_link_libraries(test_verify PRIVATE tandem::pipeline)
tandem_test(test_service test_service.cpp)
target_link_libraries(test_service PRIVATE tandem::client SQLite::SQLite3)
add_dependencies(test_service tandem tandemd)
tandem_test(test_security test_security.cpp)
target_link_libraries(test_security PRIVATE tandem::client SQLite::SQLite3)
target_compile_definitions(test_security PRIVATE TANDEM_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
add_dependencies(test_security tandem tandemd)
tandem_test(test_fuzz test_fuzz.cpp)
target_link_libraries(test_fuzz PRIVATE tandem::client)
add_dependencies(test_fuzz tandem tandemd)
tandem_test(test_ros_trajectory test_ros_trajectory.cpp)
target_link_libraries(test_ros_trajectory PRIVATE tandem::server)
add_subdirectory(interop)

# tandem and tandemd with the test-only stages of mock_stage.cpp linked in: a stage added without editing the
# pipeline, the daemon or the CLI (test_extension runs them).
add_executable(tandem_mock mock_stage.cpp)
target_link_libraries(tandem_mock PRIVATE tandem_cli)
add_executable(tandemd_mock mock_stage.cpp)
target_link_libraries(tandemd_mock PRIVATE tandemd_main)
tandem_test(test_extension test_extension.cpp)
target_link_libraries(test_extension PRIVATE tandem::client SQLite::SQLite3)
add_dependencies(test_extension tandem tandem_mock tandemd_mock)

# STEP files are written by the tests with OpenCASCADE (step_builder.cpp, the only test file that sees its headers).
set(TANDEM_STEP_BUILDER ${CMAKE_CURRENT_SOURCE_DIR}/step_builder.cpp)
set_source_files_properties(${TANDEM_STEP_BUILDER} PROPERTIES INCLUDE_DIRECTORIES "${OpenCASCADE_INCLUDE_DIR}"
  COMPILE_OPTIONS "-Wno-deprecated-declarations")
tandem_test(test_step test_step.cpp ${TANDEM_STEP_BUILDER})
target_link_libraries(test_step PRIVATE tandem::pipeline tandem::fixture tandem::client TKXDESTEP TKXCAF TKPrim TKBO)
add_dependencies(test_step tandem tandemd)
# bench/paper_tables on the example peg (README "Paper comparison").
tandem_test(test_paper_tables test_paper_tables.cpp)
target_link_libraries(test_paper_tables PRIVATE tandem::pipeline)
add_dependencies(test_paper_tables tandem paper_tables)
tandem_test(test_repair test_repair.cpp)
target_link_libraries(test_repair PRIVATE tandem::pipeline)
add_dependencies(test_repair tandem)

# The viewer page in headless Chromium (browser.cpp speaks the DevTools protocol over a pipe); pages and screenshots
# are left in build/viewer/. ctest plans the example peg and bracket once (the viewer_plan fixture) for all of its
# tests; a run that ends infeasible or failed still leaves a folder to show (the tests check what it holds).
set(TANDEM_VIEWER_PLANS ${CMAKE_BINARY_DIR}/viewer/plans)
add_test(NAME viewer_plan
  COMMAND bash -c "rm -rf \"$1\" && for e in peg bracket; do \"$0\" example $e --out \"$1/$e\" || exit 1; \"$0\" plan \"$1/$e\" --out \"$1/$e-out\" || test -f \"$1/$e-out/report.json\" || exit 1; done"
          $<TARGET_FILE:tandem> ${TANDEM_VIEWER_PLANS})
set_tests_properties(viewer_plan PROPERTIES FIXTURES_SETUP viewer_plan)
tandem_test(test_viewer test_viewer.cpp browser.cpp
  PROPERTIES FIXTURES_REQUIRED viewer_plan ENVIRONMENT "TANDEM_VIEWER_PLANS=${TANDEM_VIEWER_PLANS}")
find_package(OpenSSL REQUIRED)
target_link_libraries(test_viewer PRIVATE tandem::sim OpenSSL::Crypto)
add_dependencies(test_viewer tandem)

# Docker does not run on CI machines: check the docker files against the tree instead (see docker/check.sh).
add_test(NAME docker_files COMMAND bash ${CMAKE_SOURCE_DIR}/docker/check.sh ${CMAKE_RUNTIME_OUTPUT_DIRECTORY})
# The insertion environment: distance field, contact physics, the MDP's frame and actions, `tandem evaluate`.
tandem_test(test_insertion test_insertion.cpp)
target_link_libraries(test_insertion PRIVATE tandem::sim)
add_dependencies(test_insertion tandem)
# The insertion policies: PPO, policy.pt for plain libtorch, determinism and resume, `tandem train`.
tandem_test(test_learn test_learn.cpp)
target_link_libraries(test_learn PRIVATE tandem::learn tandem::pipeline ${TORCH_LIBRARIES})
add_dependencies(test_learn tandem)
