# tandemd — the planning daemon: DDS endpoints, request validation, SQLite job store, scheduler + worker pool.
add_library(tandem_server
  src/job_store.cpp
  src/validation.cpp
  src/daemon.cpp
)
add_library(tandem::server ALIAS tandem_server)
target_include_directories(tandem_server PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/src>)
target_link_libraries(tandem_server PUBLIC tandem::idl tandem::planner SQLite::SQLite3)

add_executable(tandemd src/main.cpp)
target_link_libraries(tandemd PRIVATE tandem_server CLI11::CLI11)
