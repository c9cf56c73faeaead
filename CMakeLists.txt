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
find_package(assimp REQUIRED)
find_package(Ceres 2.1 REQUIRED)
find_package(urdfdom REQUIRED)
find_package(CGAL 5.5 REQUIRED)
find_package(TBB REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Simbody 3.7 REQUIRED)
find_package(fastcdr REQUIRED)
find_package(fastrtps 2.9 REQUIRED)
find_package(SQLite3 REQUIRED)
find_program(FASTDDSGEN fastddsgen REQUIRED)

# Components in dependency order.
add_subdirectory(planner)
add_subdirectory(fixture)
add_subdirectory(sim)
add_subdirectory(idl)
add_subdirectory(server)

add_subdirectory(client)

if(BUILD_TESTING)
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_subdirectory(tests)
endif()
add_subdirectory(bench)
