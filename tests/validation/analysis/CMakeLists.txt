# Analysis validation: a real scene through the production loop, each case against an analytic
# answer; prints "VALIDATION case=… error=… wall_s=…". One executable per test_*.cpp here.
file(GLOB analysis_validation_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
foreach(src ${analysis_validation_sources})
  get_filename_component(name ${src} NAME_WE)
  lbdem_add_test(${name} SOURCES ${src} LIBS lbdem_scene LABEL validation TIMEOUT 600)
  target_compile_definitions(${name} PRIVATE LBDEM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
endforeach()
