add_library(lbdem_dem STATIC
  dem_bench.cpp
  dem_keys.cpp
  dem_module.cpp
  injector.cpp
  islands.cpp
  multirate.cpp
  dem_probe.cpp
  dem_solver.cpp
  dem_state.cpp
  neighbor_list.cpp
  particle_store.cpp
  time_step.cpp)
target_link_libraries(lbdem_dem PUBLIC lbdem_core lbdem_io)
