# cmake -P script behind test_paraview_opens_output: run lbdem on a tiny poiseuille_2d, then open
# its run.pvd in ParaView headless and save a screenshot. Fails on any non-zero exit status.
file(REMOVE_RECURSE ${WORK_DIR})
file(MAKE_DIRECTORY ${WORK_DIR})
set(out ${WORK_DIR}/run)
execute_process(
  COMMAND ${LBDEM} run ${SOURCE_DIR}/inputs/poiseuille_2d.toml --out ${out} --quiet
          --set simulation.end_time=0.01 --set output.frames=2
  RESULT_VARIABLE rc OUTPUT_QUIET)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "lbdem run failed (exit ${rc})")
endif()
set(ENV{LBDEM_PARAVIEW_PYTHON} ${PARAVIEW_PYTHON_DIR})
# `xvfb-run -a` can race with another X server starting or stopping at the same display number
# ("bad X server connection", seen about once in 20 runs): retry only for that.
foreach(attempt 1 2 3)
  execute_process(
    COMMAND ${XVFB_RUN} -a ${PVBATCH} ${SOURCE_DIR}/tools/check_paraview.py ${out}
            --expect velocity,pressure,density --png ${WORK_DIR}/poiseuille_2d.png
    RESULT_VARIABLE rc OUTPUT_VARIABLE log ERROR_VARIABLE err)
  if(rc EQUAL 0 OR NOT "${log}${err}" MATCHES "X server|Xvfb|GLX|cannot open display")
    break()
  endif()
  message("attempt ${attempt}: X server problem (exit ${rc}), retrying")
endforeach()
message("${log}")
if(NOT rc EQUAL 0)
  message("${err}")
  message(FATAL_ERROR "check_paraview.py failed (exit ${rc})")
endif()
if(NOT EXISTS ${WORK_DIR}/poiseuille_2d.png)
  message(FATAL_ERROR "no screenshot written")
endif()
file(SIZE ${WORK_DIR}/poiseuille_2d.png png_size)
if(png_size LESS 10000)
  message(FATAL_ERROR "screenshot ${WORK_DIR}/poiseuille_2d.png is only ${png_size} bytes")
endif()
