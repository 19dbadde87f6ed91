# TPA analysis of synthetic double-compression curves with closed-form metrics.
if(NOT TARGET pelletcal_core)
  return()
endif()
pelletcal_add_test(tpa_test SOURCES tpa_analysis_test.cpp LIBS pelletcal_core LABELS unit)
