pelletcal_add_test(optimize_test
  SOURCES target_search_test.cpp sobol_test.cpp nlopt_outcome_test.cpp
  LIBS pelletcal_optimize NLopt::nlopt
  LABELS unit)
# The Sobol generator and the NLopt outcome mapping are internal to the library
# (optimize/src); they are tested directly.
target_include_directories(optimize_test PRIVATE ${PROJECT_SOURCE_DIR}/optimize/src)
