# tandem::pipeline — composition: the stage contract, the ordered stage list, run_plan, report.json and artifacts.
# The only library that knows every stage; the daemon, the CLI, the tests and the benchmarks link it.
add_library(tandem_pipeline
  src/insertion.cpp
  src/pipeline.cpp
  src/plan_folder.cpp
  src/stages.cpp
)
add_library(tandem::pipeline ALIAS tandem_pipeline)
target_include_directories(tandem_pipeline PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(tandem_pipeline PUBLIC tandem::planner tandem::fixture tandem::sim tandem::learn PRIVATE assimp::assimp)
set_source_files_properties(src/pipeline.cpp PROPERTIES COMPILE_DEFINITIONS "TANDEM_VERSION=\"${PROJECT_VERSION}\"")
