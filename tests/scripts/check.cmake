# `hexconform check` and `quality` on a mesh made by an outside mesher: Gmsh tetrahedralizes the
# fandisk sample; the result must pass the check (conformal, no pyramid, nothing inverted) and
# the quality report must see only tets, all positive.
find_program(HC_GMSH_FOR_CHECK gmsh REQUIRED)
set(HC_CHECK_TMP ${CMAKE_CURRENT_BINARY_DIR}/tmp/check_gmsh)
file(MAKE_DIRECTORY ${HC_CHECK_TMP})
file(WRITE ${HC_CHECK_TMP}/fandisk.geo
"Merge \"${PROJECT_SOURCE_DIR}/samples/fandisk.stl\";
Surface Loop(1) = {1};
Volume(1) = {1};
")
add_test(NAME check_gmsh_tet_mesh_of_fandisk
         COMMAND ${HC_GMSH_FOR_CHECK} -3 ${HC_CHECK_TMP}/fandisk.geo -format msh41 -nt 1 -o ${HC_CHECK_TMP}/fandisk_tet.msh)
set_tests_properties(check_gmsh_tet_mesh_of_fandisk PROPERTIES FIXTURES_SETUP check_gmsh TIMEOUT 300
  FAIL_REGULAR_EXPRESSION "Error")
add_test(NAME check_passes_on_gmsh_tets COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:hexconform>
         "-DARGS=check;${HC_CHECK_TMP}/fandisk_tet.msh" -DRC=0
         "-DMATCH=PASSED;conformal: yes +pyramid-free: yes +uninverted: yes;boundary faces: [0-9]+ triangles, 0 quads"
         -P ${CMAKE_CURRENT_SOURCE_DIR}/check_cli_run.cmake)
add_test(NAME check_quality_on_gmsh_tets COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:hexconform>
         "-DARGS=quality;${HC_CHECK_TMP}/fandisk_tet.msh" -DRC=0
         "-DMATCH=tet +[0-9]+ elements, volume [0-9.e-]+ \\(100.00%\\);histogram: <=0:0 ;radius ratio R/\\(3r\\)"
         -P ${CMAKE_CURRENT_SOURCE_DIR}/check_cli_run.cmake)
set_tests_properties(check_passes_on_gmsh_tets check_quality_on_gmsh_tets PROPERTIES FIXTURES_REQUIRED check_gmsh)
