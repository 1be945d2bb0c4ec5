# The 2-million-triangle input (minutes): only with ./test.sh --full.
add_test(NAME BigInput.TwoMillionTriangles
         COMMAND test_bad_inputs --gtest_filter=BigInput.* --gtest_also_run_disabled_tests)
set_tests_properties(BigInput.TwoMillionTriangles PROPERTIES LABELS full TIMEOUT 3600)
