pelletcal_add_test(doe_test
  SOURCES
    design_test.cpp
    statistics_test.cpp
    random_test.cpp
    export_test.cpp
  LIBS pelletcal_doe nlohmann_json::nlohmann_json
  LABELS unit)
# random_test.cpp checks the private generators against their published test vectors.
target_include_directories(doe_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../../doe/src)
