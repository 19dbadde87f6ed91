# `cmake --install BUILD --prefix P` installs:
#   P/bin/pelletcal                         the program
#   P/include/pelletcal/{base,core,doe,fit,optimize,calibration}/*.h   the libraries' public headers
#   P/lib/libpelletcal_*.a                  the libraries
#   P/lib/cmake/pelletcal/                  the CMake package: find_package(pelletcal) gives
#                                           pelletcal::base, ::core, ::doe, ::fit, ::optimize, ::calibration
#   P/lib/pkgconfig/pelletcal.pc            pkg-config (all libraries; pelletcal-fit.pc for the fit library alone)
#   P/share/man/man1/pelletcal*.1           man pages made from the commands' --help
#   P/share/bash-completion/completions/pelletcal
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(PELLETCAL_LIBRARIES pelletcal_base pelletcal_core pelletcal_doe pelletcal_fit pelletcal_optimize pelletcal_calibration)
set(PELLETCAL_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/pelletcal)

foreach(lib ${PELLETCAL_LIBRARIES})
  if(NOT TARGET ${lib})
    message(STATUS "pelletcal install: ${lib} missing, nothing installed")
    return()
  endif()
  string(REPLACE "pelletcal_" "" short ${lib})
  set_target_properties(${lib} PROPERTIES EXPORT_NAME ${short})
endforeach()

if(TARGET pelletcal)
  install(TARGETS pelletcal RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
install(TARGETS ${PELLETCAL_LIBRARIES} EXPORT pelletcalTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
foreach(dir core/base core doe fit optimize optimize/calibration)
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/${dir}/include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
    FILES_MATCHING PATTERN "*.h")
endforeach()
install(EXPORT pelletcalTargets NAMESPACE pelletcal:: DESTINATION ${PELLETCAL_CMAKE_DIR})
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/pelletcalConfig.cmake.in
  ${PROJECT_BINARY_DIR}/pelletcalConfig.cmake INSTALL_DESTINATION ${PELLETCAL_CMAKE_DIR})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/pelletcalConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/pelletcalConfig.cmake ${PROJECT_BINARY_DIR}/pelletcalConfigVersion.cmake
  DESTINATION ${PELLETCAL_CMAKE_DIR})

# pkg-config: static libraries, so the libraries they use are listed too.
foreach(pc pelletcal pelletcal-fit)
  configure_file(${PROJECT_SOURCE_DIR}/cmake/${pc}.pc.in ${PROJECT_BINARY_DIR}/${pc}.pc @ONLY)
  install(FILES ${PROJECT_BINARY_DIR}/${pc}.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
endforeach()

# Man pages from the program's own --help (one for the program, one per command), made at
# install time so they always match the binary.
if(TARGET pelletcal)
  install(CODE "
    set(PELLETCAL_PROGRAM \"$<TARGET_FILE:pelletcal>\")
    set(PELLETCAL_MAN_DIR \"\$ENV{DESTDIR}\${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_MANDIR}/man1\")
    set(PELLETCAL_VERSION \"${PROJECT_VERSION}\")
    include(\"${PROJECT_SOURCE_DIR}/cmake/PelletcalManPages.cmake\")")
endif()
install(FILES ${PROJECT_SOURCE_DIR}/cmake/pelletcal-completion.bash
  DESTINATION ${CMAKE_INSTALL_DATAROOTDIR}/bash-completion/completions RENAME pelletcal)
