# The calibration campaign as a library: factor table, round decision, pooling, trends and
# whole campaigns run on a fake executor with analytic responses (no DEM, no program).
pelletcal_add_test(calibration_test
  SOURCES
    factors_test.cpp
    round_decision_test.cpp
    campaign_test.cpp
    curve_band_test.cpp
  LIBS pelletcal_calibration
  LABELS unit)
