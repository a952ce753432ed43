# tests for unit/io: atomic writes, VTK writers (read back with VTK's own readers), pvd/csv
lbdem_add_test(test_io
  SOURCES test_atomic_file.cpp test_vtk_writers.cpp test_series.cpp
  LIBS lbdem_io VTK::IOXML VTK::CommonCore VTK::CommonDataModel
  LABEL unit)

# tools/convergence.py against a fake lbdem (errors proportional to h^2 -> observed order 2)
find_program(LBDEM_SYSTEM_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(LBDEM_SYSTEM_PYTHON)
  add_test(NAME test_convergence_tool
           COMMAND ${LBDEM_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_convergence_tool.py
                   ${PROJECT_SOURCE_DIR}/tools/convergence.py
                   ${CMAKE_CURRENT_SOURCE_DIR}/fake_lbdem.py
                   ${CMAKE_CURRENT_BINARY_DIR}/convergence_tool)
  set_tests_properties(test_convergence_tool PROPERTIES LABELS unit TIMEOUT 120)
endif()

# files written by lbdem_io, read back by python VTK (tools/check_vtk.py); tools/plot_series.py
add_executable(make_sample_run make_sample_run.cpp)
target_link_libraries(make_sample_run PRIVATE lbdem_io)
if(LBDEM_SYSTEM_PYTHON)
  add_test(NAME test_output_tools
           COMMAND ${LBDEM_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_output_tools.py
                   $<TARGET_FILE:make_sample_run> ${PROJECT_SOURCE_DIR}/tools
                   ${CMAKE_CURRENT_BINARY_DIR}/output_tools)
  set_tests_properties(test_output_tools PROPERTIES LABELS unit TIMEOUT 120)
endif()

# HDF5 checkpoints: State round trip, refusals (truncated, corrupt, other version, missing entry)
lbdem_add_test(test_checkpoint SOURCES test_checkpoint.cpp LIBS lbdem_io HDF5::HDF5 LABEL unit)

# CSV headers of short real runs (one per module combination) against tools/csv_columns.json,
# the definition tools/paper_report.py reads; series.csv columns against docs/series.md's table
if(LBDEM_SYSTEM_PYTHON AND LBDEM_WITH_COUPLING AND LBDEM_WITH_ANALYSIS)
  add_test(NAME test_csv_columns
           COMMAND ${LBDEM_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_csv_columns.py
                   $<TARGET_FILE:lbdem> ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/csv_columns)
  set_tests_properties(test_csv_columns PROPERTIES LABELS unit TIMEOUT 120)
endif()

# tools/paper_report.py --report-only (and --seeds) on synthetic run trees with the headers of
# tools/csv_columns.json: every figure has data, every legend names its case, no verdict unmeasured
if(LBDEM_SYSTEM_PYTHON)
  add_test(NAME test_paper_report
           COMMAND ${LBDEM_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_paper_report.py
                   ${PROJECT_SOURCE_DIR}/tools ${CMAKE_CURRENT_BINARY_DIR}/paper_report
                   $<TARGET_FILE:lbdem>)
  set_tests_properties(test_paper_report PROPERTIES LABELS unit TIMEOUT 120)
  # tools/seed_stats.py (the intervals and tests of the seed ensembles and of island_guard)
  add_test(NAME test_seed_stats
           COMMAND ${LBDEM_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_seed_stats.py
                   ${PROJECT_SOURCE_DIR}/tools)
  set_tests_properties(test_seed_stats PROPERTIES LABELS unit TIMEOUT 60)
  # tools/tau_study.py (the τ table of docs/coupling.md) on a synthetic run tree
  add_test(NAME test_tau_study
           COMMAND ${LBDEM_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_tau_study.py
                   ${PROJECT_SOURCE_DIR}/tools ${CMAKE_CURRENT_BINARY_DIR}/tau_study)
  set_tests_properties(test_tau_study PROPERTIES LABELS unit TIMEOUT 60)
  # tools/interval_study.py (the coupling interval's table of docs/coupling.md), likewise
  add_test(NAME test_interval_study
           COMMAND ${LBDEM_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_interval_study.py
                   ${PROJECT_SOURCE_DIR}/tools ${CMAKE_CURRENT_BINARY_DIR}/interval_study)
  set_tests_properties(test_interval_study PROPERTIES LABELS unit TIMEOUT 60)
  # tools/validation_report.py's reading of the VALIDATION lines
  add_test(NAME test_validation_report
           COMMAND ${LBDEM_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_validation_report.py
                   ${PROJECT_SOURCE_DIR}/tools)
  set_tests_properties(test_validation_report PROPERTIES LABELS unit TIMEOUT 60)
endif()
