# Each option rule has one owner (issue 10): every component type's defaults pass its validate(),
# and a broken rule is reported at the manifest line of the key that broke it.
encircle_add_test(NAME test_option_rules SOURCES test_option_rules.cpp
  DEPS encircle::components encircle::test_support)
