encircle_add_test(NAME test_core SOURCES test_quantile.cpp test_check.cpp DEPS encircle::core)
