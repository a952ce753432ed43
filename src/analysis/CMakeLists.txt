# The in-run analysis (physics.md §7): needs the particles; reads the fluid when it is built.
add_library(lbdem_analysis STATIC analysis_module.cpp keys.cpp bench.cpp)
target_link_libraries(lbdem_analysis PUBLIC lbdem_core lbdem_io lbdem_dem
                      $<$<BOOL:${LBDEM_WITH_FLUID}>:lbdem_fluid>)
