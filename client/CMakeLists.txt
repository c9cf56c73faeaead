# tandem — the command-line client. `plan` and `example` run in-process; the daemon commands arrive with the
# service (tandem::client library over Fast DDS).
add_executable(tandem
  src/main.cpp
  src/progress.cpp
)
target_include_directories(tandem PRIVATE src)
target_link_libraries(tandem PRIVATE tandem::planner tandem::fixture CLI11::CLI11)
