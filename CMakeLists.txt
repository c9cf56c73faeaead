cmake_minimum_required(VERSION 3.22)
project(tandem VERSION 0.1.0 LANGUAGES CXX)
# Before any find_package: some package configs define BUILD_TESTING=OFF in the cache otherwise.
include(CTest)

# Release unless told otherwise: planning is compute-bound and the benchmarks mean nothing in Debug.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
add_compile_options(-Wall -Wextra)

# Where the benchmark assemblies and arm URDFs live (never committed: read from ../shared).
set(TANDEM_ASSETS_DEFAULT "${CMAKE_SOURCE_DIR}/../shared/assets" CACHE PATH "Default folder of shared assets")

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(fcl 0.7 REQUIRED)
find_package(ompl 1.5 REQUIRED)
find_package(assimp REQUIRED)
find_package(urdfdom REQUIRED)
find_package(CGAL 5.5 REQUIRED)
# STEP input (planner/src/geometry/step_io.cpp only). The DataExchange targets name Visualization and OCAF toolkits.
# Its version file accepts exact versions only (7.6.3, not 7.6): the minor version is checked here instead.
find_package(OpenCASCADE REQUIRED COMPONENTS FoundationClasses ModelingData ModelingAlgorithms Visualization
             ApplicationFramework DataExchange)
if(OpenCASCADE_VERSION VERSION_LESS 7.6)
  message(FATAL_ERROR "OpenCASCADE 7.6 or newer is needed for STEP input, found ${OpenCASCADE_VERSION}")
endif()
find_package(TBB REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Simbody 3.7 REQUIRED)
find_package(fastcdr REQUIRED)
find_package(fastrtps 2.9 REQUIRED)
find_package(SQLite3 REQUIRED)
find_program(FASTDDSGEN fastddsgen REQUIRED)
# The insertion policies (learn/): libtorch from Debian's libtorch-dev.
find_package(Torch REQUIRED)

# Components in dependency order.
add_subdirectory(planner)
add_subdirectory(fixture)
add_subdirectory(sim)
add_subdirectory(learn)
add_subdirectory(pipeline)
add_subdirectory(idl)
add_subdirectory(server)

add_subdirectory(client)
# The Cyclone DDS client in C that integrators start from (README "DDS interface"); tests/interop runs it.
add_subdirectory(examples/mes_client)

# The layers depend one way: planner <- fixture, sim <- learn <- pipeline <- server, client. Configuring fails if a
# library links a layer above it.
function(tandem_forbid_links target)
  get_target_property(direct ${target} LINK_LIBRARIES)
  get_target_property(interface ${target} INTERFACE_LINK_LIBRARIES)
  foreach(lib IN LISTS direct interface)
    string(REGEX REPLACE "^tandem::" "tandem_" name "${lib}")
    if(name IN_LIST ARGN)
      message(FATAL_ERROR "${target} links ${lib}: the layers run planner <- fixture, sim <- learn <- pipeline <- server, client")
    endif()
  endforeach()
endfunction()
tandem_forbid_links(tandem_planner tandem_fixture tandem_sim tandem_learn tandem_pipeline tandem_server tandem_client tandem_idl)
tandem_forbid_links(tandem_fixture tandem_sim tandem_learn tandem_pipeline tandem_server tandem_client tandem_idl)
tandem_forbid_links(tandem_sim tandem_fixture tandem_learn tandem_pipeline tandem_server tandem_client tandem_idl)
tandem_forbid_links(tandem_learn tandem_fixture tandem_pipeline tandem_server tandem_client tandem_idl)
tandem_forbid_links(tandem_pipeline tandem_server tandem_client tandem_idl)
tandem_forbid_links(tandem_client tandem_planner tandem_fixture tandem_sim tandem_learn tandem_pipeline tandem_server)

if(BUILD_TESTING)
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_subdirectory(tests)
endif()
add_subdirectory(bench)
