# The random conversion sweep at full size (1,000 seeded cases; the default suite runs 200).
add_test(NAME convert_random_1000 COMMAND test_convert --gtest_filter=ConvertRandom.*)
set_tests_properties(convert_random_1000 PROPERTIES ENVIRONMENT HC_RANDOM_CASES=1000 LABELS full TIMEOUT 1800)
