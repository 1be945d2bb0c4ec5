# The whole pipeline on every sample at the default size and at half of it: long, LABELS full.
add_test(NAME mesher_full_samples COMMAND test_mesher --gtest_filter=Samples/FullPipeline.*)
set_tests_properties(mesher_full_samples PROPERTIES ENVIRONMENT HC_FULL=1 LABELS full TIMEOUT 7200)
