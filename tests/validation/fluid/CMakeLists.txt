# Fluid validation: each case asserts against an analytic answer and prints
# "VALIDATION case=… error=… wall_s=…".
function(lbdem_fluid_validation name)
  lbdem_add_test(${name} SOURCES ${name}.cpp LIBS lbdem_scene lbdem_fluid LABEL validation
                 TIMEOUT 600)
  target_compile_definitions(${name} PRIVATE LBDEM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
endfunction()

lbdem_fluid_validation(test_poiseuille)
lbdem_fluid_validation(test_pipe)
lbdem_fluid_validation(test_inlet_outlet)
lbdem_fluid_validation(test_taylor_green)
lbdem_fluid_validation(test_porous)
lbdem_fluid_validation(test_conservation)
lbdem_fluid_validation(test_stability)
