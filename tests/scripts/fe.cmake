# The CalculiX tests build TetGen meshes of their own (the peer in the cantilever comparison).
if(TARGET test_fe_ccx)
  target_link_libraries(test_fe_ccx PRIVATE tetgen::tetgen)
endif()
# Every sample at the mesher's default size (about 100,000 elements) through ccx: long, LABELS full.
add_test(NAME fe_full_samples_ccx COMMAND test_fe_ccx --gtest_filter=Samples/CcxSamples.DefaultSize/*)
set_tests_properties(fe_full_samples_ccx PROPERTIES ENVIRONMENT HC_FULL=1 LABELS full TIMEOUT 7200)
