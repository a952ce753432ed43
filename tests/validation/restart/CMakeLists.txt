# Restart validation: a run continued from a checkpoint is bitwise the uninterrupted run
# (checkpoints entry by entry, series.csv, run.pvd and frames byte for byte), at 1 and 2 threads;
# the SIGTERM path with the lbdem binary as a child process. One executable per test_*.cpp.
file(GLOB restart_validation_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
foreach(src ${restart_validation_sources})
  get_filename_component(name ${src} NAME_WE)
  lbdem_add_test(${name} SOURCES ${src} LIBS lbdem_scene LABEL validation TIMEOUT 300)
  target_compile_definitions(${name} PRIVATE LBDEM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                             LBDEM_BINARY="$<TARGET_FILE:lbdem>")
  add_dependencies(${name} lbdem)
endforeach()
