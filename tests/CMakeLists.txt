include(GoogleTest)
# lbdem_add_test(NAME SOURCES... LIBS ... LABEL unit|validation [TIMEOUT s])
function(lbdem_add_test name)
  cmake_parse_arguments(T "" "LABEL;TIMEOUT" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main)
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 120)
  endif()
  gtest_discover_tests(${name} PROPERTIES LABELS ${T_LABEL} TIMEOUT ${T_TIMEOUT}
                       DISCOVERY_TIMEOUT 60)
endfunction()

add_subdirectory(unit/core)
add_subdirectory(unit/io)
if(LBDEM_WITH_FLUID)
  add_subdirectory(unit/fluid)
  add_subdirectory(validation/fluid)
endif()
if(LBDEM_WITH_DEM)
  add_subdirectory(unit/dem)
  add_subdirectory(validation/dem)
endif()
if(LBDEM_WITH_COUPLING)
  add_subdirectory(unit/coupling)
  add_subdirectory(validation/coupling)
  add_subdirectory(validation/restart)
endif()
if(LBDEM_WITH_ANALYSIS)
  add_subdirectory(unit/analysis)
  if(LBDEM_WITH_COUPLING)
    add_subdirectory(validation/analysis)
  endif()
endif()

# End-to-end command-line checks (exit codes, messages, output folder, threads).
find_program(LBDEM_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(LBDEM_PYTHON AND LBDEM_WITH_FLUID AND LBDEM_WITH_DEM)
  add_test(NAME test_cli
           COMMAND ${LBDEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_cli.py
                   $<TARGET_FILE:lbdem> ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/cli)
  set_tests_properties(test_cli PROPERTIES LABELS unit TIMEOUT 600)
  add_test(NAME test_faults
           COMMAND ${LBDEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_faults.py
                   $<TARGET_FILE:lbdem> ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/faults)
  set_tests_properties(test_faults PROPERTIES LABELS unit TIMEOUT 600)
  add_test(NAME test_paper_decks
           COMMAND ${LBDEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_paper_decks.py
                   $<TARGET_FILE:lbdem> ${PROJECT_SOURCE_DIR})
  set_tests_properties(test_paper_decks PROPERTIES LABELS unit TIMEOUT 300)
  # tools/fuzz_decks.py, a fixed seed: mutated decks, --set values and command lines through
  # check and a few steps of run; fails on a crash, a hang, NaN/Inf in the output, a file
  # overwritten or written outside --out, or a lie (README, "Fuzzing"). Label fuzz, not unit:
  # the sanitizer step (ctest -L unit under ASan) cannot run it under its 4 GiB RLIMIT_AS.
  add_test(NAME test_fuzz_decks
           COMMAND ${LBDEM_PYTHON} ${PROJECT_SOURCE_DIR}/tools/fuzz_decks.py
                   --lbdem $<TARGET_FILE:lbdem> --seed 1 --count 240 --jobs 2 --timeout 20
                   --work ${CMAKE_CURRENT_BINARY_DIR}/fuzz)
  set_tests_properties(test_fuzz_decks PROPERTIES LABELS fuzz TIMEOUT 600)
endif()
if(LBDEM_PYTHON)
  # the fuzz harness's classifier against a fake lbdem: it detects a crash, a hang, a NaN, ...
  add_test(NAME test_fuzz_classifier
           COMMAND ${LBDEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_fuzz_classifier.py
                   ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/fuzz_classifier)
  set_tests_properties(test_fuzz_classifier PROPERTIES LABELS unit TIMEOUT 120)
endif()
add_subdirectory(paraview)
