pelletcal_add_test(doe_test
  SOURCES
    design_test.cpp
    statistics_test.cpp
    random_test.cpp
    export_test.cpp
  LIBS pelletcal_doe pelletcal_base nlohmann_json::nlohmann_json
  LABELS unit)
