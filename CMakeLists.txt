cmake_minimum_required(VERSION 3.25)
# C: FindHDF5 probes the HDF5 C library with a C test program (no C sources in lbdem).
project(lbdem VERSION 0.1.0 LANGUAGES C CXX)

# Modules: a module that is switched off is not compiled and the binary does not know it.
option(LBDEM_WITH_FLUID "Build the lattice Boltzmann fluid module" ON)
option(LBDEM_WITH_DEM "Build the discrete element (particle) module" ON)
# The coupling joins the two: built when both are.
if(LBDEM_WITH_FLUID AND LBDEM_WITH_DEM)
  set(LBDEM_WITH_COUPLING ON)
else()
  set(LBDEM_WITH_COUPLING OFF)
endif()
# The in-run analysis (aggregates, crossings, profiles, Δp) measures particles: needs the DEM.
option(LBDEM_WITH_ANALYSIS "Build the analysis module (needs the DEM)" ON)
if(LBDEM_WITH_ANALYSIS AND NOT LBDEM_WITH_DEM)
  message(STATUS "LBDEM_WITH_ANALYSIS needs LBDEM_WITH_DEM: the analysis is not built")
  set(LBDEM_WITH_ANALYSIS OFF)
endif()
option(LBDEM_BUILD_TESTS "Build the GoogleTest suites" ON)
set(LBDEM_NATIVE ON CACHE BOOL "Compile for the host CPU (-march=native)")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(fmt REQUIRED)
find_package(CLI11 REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(VTK REQUIRED COMPONENTS CommonCore CommonDataModel IOXML)
# Checkpoints: the serial HDF5 C library (Debian libhdf5-dev), never the MPI variant.
set(HDF5_PREFER_PARALLEL FALSE)
find_package(HDF5 REQUIRED COMPONENTS C)

add_library(lbdem_options INTERFACE)
target_compile_options(lbdem_options INTERFACE -Wall -Wextra -Wpedantic
                       $<$<BOOL:${LBDEM_NATIVE}>:-march=native>)
# Bitwise thread-independent results and exact analytic checks need strict IEEE arithmetic.
target_compile_options(lbdem_options INTERFACE -fno-fast-math -ffp-contract=off)
target_include_directories(lbdem_options INTERFACE ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(lbdem_options INTERFACE OpenMP::OpenMP_CXX Eigen3::Eigen fmt::fmt)
target_compile_definitions(lbdem_options INTERFACE
  LBDEM_VERSION="${PROJECT_VERSION}"
  $<$<BOOL:${LBDEM_WITH_FLUID}>:LBDEM_WITH_FLUID=1>
  $<$<BOOL:${LBDEM_WITH_DEM}>:LBDEM_WITH_DEM=1>
  $<$<BOOL:${LBDEM_WITH_COUPLING}>:LBDEM_WITH_COUPLING=1>
  $<$<BOOL:${LBDEM_WITH_ANALYSIS}>:LBDEM_WITH_ANALYSIS=1>)

add_subdirectory(src)

if(LBDEM_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
