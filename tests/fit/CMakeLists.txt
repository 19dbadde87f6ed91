# Reference data (statsmodels) come from tests/data/fit/make_reference.py.
pelletcal_add_test(fit_test
  SOURCES
    reference_test.cpp
    paper_golden_test.cpp
    response_surface_test.cpp
    actual_units_test.cpp
    line_fit_test.cpp
    mean_interval_test.cpp
    diagnostics_test.cpp
  LIBS pelletcal_fit nlohmann_json::nlohmann_json
  LABELS unit)
