add_library(lbdem_fluid STATIC fluid_module.cpp fluid_solver.cpp keys.cpp bench.cpp)
target_link_libraries(lbdem_fluid PUBLIC lbdem_core lbdem_io)
# the sweep is the hot loop: full optimisation whatever the build type says
set_source_files_properties(fluid_solver.cpp PROPERTIES COMPILE_OPTIONS "-O3")
