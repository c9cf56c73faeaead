# tandem::client — the client library over Fast DDS (submit, status, watch, cancel, list, fetch) that the CLI uses
# and an MES integration can link.
add_library(tandem_client
  src/client.cpp
)
add_library(tandem::client ALIAS tandem_client)
target_include_directories(tandem_client PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
# planner only for mesh_extensions(): the client sends exactly the files the daemon can load.
target_link_libraries(tandem_client PUBLIC tandem::idl PRIVATE tandem::planner)

# tandem — the command-line client. `plan` and `example` run in-process; the daemon commands use tandem::client.
add_executable(tandem
  src/main.cpp
  src/progress.cpp
  src/daemon_commands.cpp
  src/part_table.cpp
)
target_include_directories(tandem PRIVATE src)
target_link_libraries(tandem PRIVATE tandem::client tandem::planner tandem::fixture CLI11::CLI11)
