# One static library per folder; the binary links only the modules that are switched on.
# The source revision of the build (core/build_id.hpp): rewritten at every build only when it
# changed, so an unchanged checkout recompiles nothing.
set(LBDEM_BUILD_ID_HEADER ${PROJECT_BINARY_DIR}/generated/lbdem_build_id.h)
add_custom_target(lbdem_build_id ALL
  COMMAND ${CMAKE_COMMAND} -DSRC=${PROJECT_SOURCE_DIR} -DOUT=${LBDEM_BUILD_ID_HEADER}
          -P ${PROJECT_SOURCE_DIR}/cmake/build_id.cmake
  BYPRODUCTS ${LBDEM_BUILD_ID_HEADER}
  COMMENT "source revision of the build"
  VERBATIM)

add_library(lbdem_core STATIC
  core/bandwidth.cpp
  core/build_id.cpp
  core/stop.cpp
  scene/common_keys.cpp
  scene/deck.cpp
  scene/geometry.cpp)
target_link_libraries(lbdem_core PUBLIC lbdem_options tomlplusplus::tomlplusplus)
target_include_directories(lbdem_core PRIVATE ${PROJECT_BINARY_DIR}/generated)
add_dependencies(lbdem_core lbdem_build_id)

add_subdirectory(io)

if(LBDEM_WITH_FLUID)
  add_subdirectory(fluid)
endif()
if(LBDEM_WITH_DEM)
  add_subdirectory(dem)
endif()
if(LBDEM_WITH_COUPLING)
  add_subdirectory(coupling)
endif()
if(LBDEM_WITH_ANALYSIS)
  add_subdirectory(analysis)
endif()

add_library(lbdem_scene STATIC scene/simulation.cpp scene/restart.cpp scene/run_folder.cpp scene/schema.cpp scene/modules.cpp
  scene/progress.cpp $<$<BOOL:${LBDEM_WITH_COUPLING}>:scene/coupled_bench.cpp>
  $<$<BOOL:${LBDEM_WITH_COUPLING}>:scene/channel_bench.cpp>)
target_link_libraries(lbdem_scene PUBLIC lbdem_core lbdem_io
  $<$<BOOL:${LBDEM_WITH_FLUID}>:lbdem_fluid>
  $<$<BOOL:${LBDEM_WITH_DEM}>:lbdem_dem>
  $<$<BOOL:${LBDEM_WITH_COUPLING}>:lbdem_coupling>
  $<$<BOOL:${LBDEM_WITH_ANALYSIS}>:lbdem_analysis>)
target_link_libraries(lbdem_scene PRIVATE VTK::CommonCore)

add_executable(lbdem app/main.cpp)
target_link_libraries(lbdem PRIVATE lbdem_scene CLI11::CLI11)
# The binary sits at the top of the build folder: build/<preset>/lbdem.
set_target_properties(lbdem PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
