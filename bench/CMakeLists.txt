# Benchmarks print a table and the command that produced it; they are programs, not tests.
add_executable(bench_load bench_load.cpp)
target_link_libraries(bench_load PRIVATE tandem::pipeline)
add_executable(bench_ik bench_ik.cpp)
target_link_libraries(bench_ik PRIVATE tandem::pipeline)
add_executable(bench_precedence bench_precedence.cpp)
target_link_libraries(bench_precedence PRIVATE tandem::pipeline)
add_executable(bench_service bench_service.cpp)
target_link_libraries(bench_service PRIVATE tandem::client tandem::pipeline)
add_executable(bench_grasps bench_grasps.cpp)
target_link_libraries(bench_grasps PRIVATE tandem::pipeline)
add_executable(bench_sequence bench_sequence.cpp)
target_link_libraries(bench_sequence PRIVATE tandem::pipeline)
# STEP load + tessellation and mesh repair times (issue #16); its STEP assembly is written with OpenCASCADE by the
# tests' step_builder.cpp.
add_executable(bench_intake bench_intake.cpp ${CMAKE_SOURCE_DIR}/tests/step_builder.cpp)
set_source_files_properties(${CMAKE_SOURCE_DIR}/tests/step_builder.cpp PROPERTIES
  INCLUDE_DIRECTORIES "${OpenCASCADE_INCLUDE_DIR}" COMPILE_OPTIONS "-Wno-deprecated-declarations")
target_include_directories(bench_intake PRIVATE ${CMAKE_SOURCE_DIR}/tests)
target_link_libraries(bench_intake PRIVATE tandem::pipeline TKXDESTEP TKXCAF TKPrim TKBO)
add_executable(bench_verify bench_verify.cpp)
target_link_libraries(bench_verify PRIVATE tandem::pipeline)
add_executable(bench_fixture bench_fixture.cpp)
target_link_libraries(bench_fixture PRIVATE tandem::pipeline)
add_executable(bench_motion bench_motion.cpp)
target_link_libraries(bench_motion PRIVATE tandem::pipeline)
# The paper comparison (README "Paper comparison"): the whole pipeline per assembly beside the paper's Tables 1 and 2,
# with the progress bar of `tandem plan` (client/src/progress.cpp).
add_executable(paper_tables paper_tables.cpp)
target_link_libraries(paper_tables PRIVATE tandem::pipeline tandem_progress)
# The insertion environment (issue: Insertion simulation): throughput, memory and Table 3's open-loop row.
add_executable(bench_insertion bench_insertion.cpp)
target_link_libraries(bench_insertion PRIVATE tandem::pipeline)
# Table 3 with the learned policies (issue: Insertion learning): specialists trained here, the shipped generalist.
add_executable(bench_learn bench_learn.cpp)
target_link_libraries(bench_learn PRIVATE tandem::pipeline)
