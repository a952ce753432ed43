# Optional: does ParaView open what lbdem writes? Runs lbdem on a tiny poiseuille_2d and opens
# the output with ParaView's PVDReader headless (tools/check_paraview.py under xvfb-run pvbatch),
# including a screenshot. Added only where pvbatch, xvfb-run and ParaView's Python modules are
# found (Debian: paraview + xvfb; python3-paraview conflicts with python3-vtk9, so unpack it into
# /opt/paraview-python: see tools/check_paraview.py).
find_program(PVBATCH pvbatch)
find_program(XVFB_RUN xvfb-run)
find_path(PARAVIEW_PYTHON_DIR paraview/simple.py
          PATHS $ENV{LBDEM_PARAVIEW_PYTHON} /opt/paraview-python/usr/lib/python3/dist-packages
                /usr/lib/python3/dist-packages
          NO_DEFAULT_PATH)
if(PVBATCH AND XVFB_RUN AND PARAVIEW_PYTHON_DIR AND TARGET lbdem)
  add_test(NAME test_paraview_opens_output
           COMMAND ${CMAKE_COMMAND}
                   -DLBDEM=$<TARGET_FILE:lbdem>
                   -DPVBATCH=${PVBATCH}
                   -DXVFB_RUN=${XVFB_RUN}
                   -DPARAVIEW_PYTHON_DIR=${PARAVIEW_PYTHON_DIR}
                   -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
                   -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/paraview_out
                   -P ${CMAKE_CURRENT_LIST_DIR}/run_check.cmake)
  set_tests_properties(test_paraview_opens_output PROPERTIES LABELS unit TIMEOUT 300)
else()
  message(STATUS "test_paraview_opens_output not added (needs pvbatch, xvfb-run and "
                 "ParaView's Python modules: pvbatch='${PVBATCH}' xvfb-run='${XVFB_RUN}' "
                 "paraview/simple.py in '${PARAVIEW_PYTHON_DIR}')")
endif()
