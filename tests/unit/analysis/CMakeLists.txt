# tests for unit/analysis: the pure kernels (union-find, aggregates, crossings, profile bins)
lbdem_add_test(test_analysis_kernels SOURCES test_analysis_kernels.cpp LIBS lbdem_core LABEL unit)
# the module on a small scripted DEM scene: checkpoint round trip, deck refusals
lbdem_add_test(test_analysis_module SOURCES test_analysis_module.cpp LIBS lbdem_scene LABEL unit)
target_compile_definitions(test_analysis_module PRIVATE LBDEM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
