# Runs `EXE ARGS...` and checks its exit code and that its output (stdout and stderr together)
# matches every regex in MATCH.
# cmake -DEXE=... "-DARGS=check;file.msh" -DRC=0 "-DMATCH=re1;re2" -P check_cli_run.cmake
execute_process(COMMAND "${EXE}" ${ARGS} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err TIMEOUT 300)
message("${out}${err}")
if(NOT rc EQUAL RC)
  message(FATAL_ERROR "exit code ${rc}, expected ${RC}")
endif()
foreach(re IN LISTS MATCH)
  if(NOT "${out}${err}" MATCHES "${re}")
    message(FATAL_ERROR "output does not match '${re}'")
  endif()
endforeach()
