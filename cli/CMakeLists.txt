file(GLOB PELLETCAL_CLI_SOURCES CONFIGURE_DEPENDS *.cpp)
foreach(dep pelletcal_core pelletcal_doe pelletcal_fit pelletcal_optimize pelletcal_calibration)
  if(NOT TARGET ${dep})
    message(STATUS "pelletcal: ${dep} missing, executable skipped")
    return()
  endif()
endforeach()
# Everything but main() is an object library, so the fuzz targets (fuzz/) link the same
# readers the program uses.
list(FILTER PELLETCAL_CLI_SOURCES EXCLUDE REGEX "/main\\.cpp$")
add_library(pelletcal_cli OBJECT ${PELLETCAL_CLI_SOURCES})
target_compile_definitions(pelletcal_cli PUBLIC PELLETCAL_VERSION="${PROJECT_VERSION}")
target_link_libraries(pelletcal_cli PUBLIC pelletcal_calibration pelletcal_base pelletcal_core pelletcal_doe pelletcal_fit pelletcal_optimize
  nlohmann_json::nlohmann_json HDF5::HDF5 ZLIB::ZLIB Threads::Threads)
target_link_libraries(pelletcal_cli PRIVATE pelletcal_warnings)
if(TARGET tomlplusplus::tomlplusplus)
  target_link_libraries(pelletcal_cli PUBLIC tomlplusplus::tomlplusplus)
endif()
if(TARGET CLI11::CLI11)
  target_link_libraries(pelletcal_cli PUBLIC CLI11::CLI11)
endif()
add_executable(pelletcal main.cpp)
target_link_libraries(pelletcal PRIVATE pelletcal_cli pelletcal_warnings)

# Optional: distribute campaign runs over the ranks of an MPI job (OpenMPI from Debian).
find_package(MPI COMPONENTS C QUIET)
if(MPI_C_FOUND)
  target_link_libraries(pelletcal_cli PUBLIC MPI::MPI_C)
  target_compile_definitions(pelletcal_cli PUBLIC PELLETCAL_HAVE_MPI)
  message(STATUS "pelletcal: MPI support on")
endif()

# Fingerprint of the code that turns a run's inputs into its stored results (the engine, the
# configuration loader, the TPA analysis and the run file writer). It is part of every
# campaign journal file name, so a rebuilt engine never reuses runs of an older one.
file(GLOB_RECURSE PELLETCAL_ENGINE_FILES CONFIGURE_DEPENDS
  ${PROJECT_SOURCE_DIR}/core/*.h ${PROJECT_SOURCE_DIR}/core/*.cpp)
list(APPEND PELLETCAL_ENGINE_FILES ${CMAKE_CURRENT_SOURCE_DIR}/sim_config.cpp ${CMAKE_CURRENT_SOURCE_DIR}/hdf5_output.cpp)
list(SORT PELLETCAL_ENGINE_FILES)
set(PELLETCAL_ENGINE_DIGESTS "")
foreach(f ${PELLETCAL_ENGINE_FILES})
  file(SHA256 ${f} digest)
  string(APPEND PELLETCAL_ENGINE_DIGESTS "${digest}")
endforeach()
string(SHA256 PELLETCAL_ENGINE_HASH "${PELLETCAL_ENGINE_DIGESTS}")
string(SUBSTRING "${PELLETCAL_ENGINE_HASH}" 0 16 PELLETCAL_ENGINE_HASH)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${PELLETCAL_ENGINE_FILES})
set_source_files_properties(campaign.cpp PROPERTIES COMPILE_DEFINITIONS PELLETCAL_ENGINE_HASH="${PELLETCAL_ENGINE_HASH}")
