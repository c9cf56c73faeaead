# Benchmarks print a table and the command that produced it; they are programs, not tests.
add_executable(bench_load bench_load.cpp)
target_link_libraries(bench_load PRIVATE tandem::planner)
add_executable(bench_ik bench_ik.cpp)
target_link_libraries(bench_ik PRIVATE tandem::planner)
add_executable(bench_precedence bench_precedence.cpp)
target_link_libraries(bench_precedence PRIVATE tandem::planner)
add_executable(bench_service bench_service.cpp)
target_link_libraries(bench_service PRIVATE tandem::client tandem::fixture)
