# Readers and writers seen from outside: meshio and gmsh read what we write; `hexconform info`
# on the samples and on broken inputs. The files come from test_io's OutsideReaders fixture.
set(HC_IO_TMP ${CMAKE_CURRENT_BINARY_DIR}/tmp)
add_test(NAME io_write_outside_files COMMAND test_io --gtest_filter=OutsideReaders.*)
set_tests_properties(io_write_outside_files PROPERTIES FIXTURES_SETUP io_outside)

# Debian's meshio lives in /usr/bin/python3's dist-packages; prefer that interpreter.
find_program(HC_SYSTEM_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT HC_SYSTEM_PYTHON3)
  find_program(HC_SYSTEM_PYTHON3 python3 REQUIRED)
endif()
add_test(NAME io_meshio_reads_our_files
         COMMAND ${HC_SYSTEM_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/io_outside_readers.py ${HC_IO_TMP}/outside
                 $<TARGET_FILE:hexconform>)
set_tests_properties(io_meshio_reads_our_files PROPERTIES FIXTURES_REQUIRED io_outside TIMEOUT 120)

find_program(HC_GMSH gmsh REQUIRED)
# gmsh exits 0 even when loading fails, so the verdict comes from its log.
add_test(NAME io_gmsh_check_reads_our_msh COMMAND ${HC_GMSH} ${HC_IO_TMP}/outside/every_type.msh -check)
set_tests_properties(io_gmsh_check_reads_our_msh PROPERTIES FIXTURES_REQUIRED io_outside TIMEOUT 120
  PASS_REGULAR_EXPRESSION "Done checking mesh coherence" FAIL_REGULAR_EXPRESSION "Error|rror loading")
# Gmsh's own Jacobians of our elements (linear and quadratic): all positive and constant (straight
# sided) when our node permutations match Gmsh's ordering.
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/io_gmsh_jacobians.geo
"Merge \"${HC_IO_TMP}/outside/every_type.msh\";
Plugin(AnalyseMeshQuality).JacobianDeterminant = 1;
Plugin(AnalyseMeshQuality).CreateView = 0;
Plugin(AnalyseMeshQuality).Run;
")
add_test(NAME io_gmsh_jacobians_of_our_msh COMMAND ${HC_GMSH} ${CMAKE_CURRENT_BINARY_DIR}/io_gmsh_jacobians.geo -0)
set_tests_properties(io_gmsh_jacobians_of_our_msh PROPERTIES FIXTURES_REQUIRED io_outside TIMEOUT 120
  PASS_REGULAR_EXPRESSION "minJ/maxJ = +1, +1, +1 "
  FAIL_REGULAR_EXPRESSION "Error|minJ += +-|non-constant")

# Files Gmsh itself writes from ours (MSH 4.1, MSH 2.2, legacy VTK 2.0) read back by us with every
# element, region and orientation intact.
foreach(out g41.msh g22.msh g.vtk)
  file(MAKE_DIRECTORY ${HC_IO_TMP}/gmsh_${out})  # one folder each: info checks nothing appears beside
  if(out STREQUAL "g41.msh")
    set(gfmt msh41)
  elseif(out STREQUAL "g22.msh")
    set(gfmt msh22)
  else()
    set(gfmt vtk)
  endif()
  add_test(NAME io_gmsh_writes_${out} COMMAND ${HC_GMSH} ${HC_IO_TMP}/outside/every_type.msh -0 -format ${gfmt}
           -o ${HC_IO_TMP}/gmsh_${out}/${out})
  set_tests_properties(io_gmsh_writes_${out} PROPERTIES FIXTURES_REQUIRED io_outside FIXTURES_SETUP io_gmsh_${out}
    FAIL_REGULAR_EXPRESSION "Error")
  set(match "nodes +136;elements +14;hex20 +2;prism15 +2;tet10 +2;pyramid5 +2;inverted +0 ")
  if(NOT out STREQUAL "g.vtk")
    string(APPEND match ";regions +4")
  endif()
  if(out STREQUAL "g22.msh")
    string(APPEND match ";Gmsh MSH 2.2")
  endif()
  add_test(NAME io_info_reads_gmsh_${out} COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:hexconform>
           -DFILE=${HC_IO_TMP}/gmsh_${out}/${out} -DRC=0 "-DMATCH=${match}" -P ${CMAKE_CURRENT_SOURCE_DIR}/io_cli_check.cmake)
  set_tests_properties(io_info_reads_gmsh_${out} PROPERTIES FIXTURES_REQUIRED io_gmsh_${out})
endforeach()

# `hexconform info` on every sample: closed, manifold, oriented, outward.
file(GLOB HC_IO_SAMPLES ${PROJECT_SOURCE_DIR}/samples/*.stl)
foreach(stl ${HC_IO_SAMPLES})
  get_filename_component(name ${stl} NAME_WE)
  add_test(NAME io_info_${name} COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:hexconform> -DFILE=${stl} -DRC=0
           "-DMATCH=closed +yes;manifold +yes;oriented +yes;normals point outward;components +1\n"
           -P ${CMAKE_CURRENT_SOURCE_DIR}/io_cli_check.cmake)
endforeach()
add_test(NAME io_info_json COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:hexconform>
         -DFILE=${PROJECT_SOURCE_DIR}/samples/housing_t13.stl -DRC=0 -DJSON=1
         "-DMATCH=\"closed\": true;\"triangles\": 1580;\"vertices\": 788;\"format\": \"ASCII STL\""
         -P ${CMAKE_CURRENT_SOURCE_DIR}/io_cli_check.cmake)
add_test(NAME io_info_volume_mesh COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:hexconform>
         -DFILE=${HC_IO_TMP}/outside/every_type.msh -DRC=0
         "-DMATCH=nodes +136;elements +14;hex20 +2;pyramid5 +2;regions +4;inverted +0 "
         -P ${CMAKE_CURRENT_SOURCE_DIR}/io_cli_check.cmake)
set_tests_properties(io_info_volume_mesh PROPERTIES FIXTURES_REQUIRED io_outside)

# Broken inputs (written by the fixture, one per folder): exit 2, the file named, nothing written.
foreach(bad empty.stl truncated.stl garbage.stl nan.stl missing_node.msh mesh.xyz)
  add_test(NAME io_info_bad_${bad} COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:hexconform>
           -DFILE=${HC_IO_TMP}/bad/${bad}/${bad} -DRC=2 "-DMATCH=error: .*${bad}"
           -P ${CMAKE_CURRENT_SOURCE_DIR}/io_cli_check.cmake)
  set_tests_properties(io_info_bad_${bad} PROPERTIES FIXTURES_REQUIRED io_outside)
endforeach()

# CalculiX parses our .inp (C3D20 continuation lines, sets of sets) and finds every element's
# Jacobian positive: a minimal deck around it (all nodes held in x and y, pushed in z).
find_program(HC_CCX ccx REQUIRED)
set(HC_IO_CCX_DIR ${CMAKE_CURRENT_BINARY_DIR}/tmp/ccx)
file(MAKE_DIRECTORY ${HC_IO_CCX_DIR})
file(WRITE ${HC_IO_CCX_DIR}/deck.inp
"*INCLUDE, INPUT=${HC_IO_TMP}/outside/every_type.inp
*MATERIAL, NAME=STEEL
*ELASTIC
210000., 0.3
*SOLID SECTION, ELSET=EALL, MATERIAL=STEEL
*STEP
*STATIC
*BOUNDARY
NALL, 1, 2, 0.
*CLOAD
NALL, 3, 1.
*END STEP
")
add_test(NAME io_calculix_runs_our_inp COMMAND ${HC_CCX} deck WORKING_DIRECTORY ${HC_IO_CCX_DIR})
set_tests_properties(io_calculix_runs_our_inp PROPERTIES FIXTURES_REQUIRED io_outside TIMEOUT 120
  PASS_REGULAR_EXPRESSION "Job finished" FAIL_REGULAR_EXPRESSION "ERROR|nonpositive")
