# Writes man pages from the program's --help: pelletcal.1 (the overview and its command list)
# and pelletcal-COMMAND.1 per command. Run at install time with PELLETCAL_PROGRAM,
# PELLETCAL_MAN_DIR and PELLETCAL_VERSION set (cmake/PelletcalInstall.cmake).
function(pelletcal_roff text out)
  # Backslashes and leading dots/quotes would be roff requests; the help text is shown as is.
  string(REPLACE "\\" "\\e" text "${text}")
  string(REGEX REPLACE "(^|\n)([.'])" "\\1\\\\&\\2" text "${text}")
  set(${out} "${text}" PARENT_SCOPE)
endfunction()

function(pelletcal_man_page name summary help_text)
  string(TIMESTAMP today "%Y-%m-%d" UTC)
  string(REPLACE "${PELLETCAL_PROGRAM}" "pelletcal" help_text "${help_text}")
  pelletcal_roff("${help_text}" body)
  file(WRITE "${PELLETCAL_MAN_DIR}/${name}.1"
    ".TH ${name} 1 \"${today}\" \"pelletcal ${PELLETCAL_VERSION}\" \"User Commands\"\n"
    ".SH NAME\n${name} \\- ${summary}\n"
    ".SH DESCRIPTION\n.nf\n${body}\n.fi\n"
    ".SH SEE ALSO\npelletcal(1); the documentation in docs/ of the source tree.\n")
endfunction()

file(MAKE_DIRECTORY "${PELLETCAL_MAN_DIR}")
execute_process(COMMAND "${PELLETCAL_PROGRAM}" --help OUTPUT_VARIABLE top RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "pelletcal --help failed (${rc}); man pages not written")
endif()
pelletcal_man_page(pelletcal "calibrate a bonded-particle DEM model of pellet feed" "${top}")
message(STATUS "Installing: ${PELLETCAL_MAN_DIR}/pelletcal.1")
# Commands: the indented first words of the lines after "Subcommands:" (CLI11's layout).
# (";" would split the CMake list: summaries may contain it.)
string(REPLACE ";" "," top_list "${top}")
string(REGEX MATCH "[Ss][Uu][Bb][Cc][Oo][Mm][Mm][Aa][Nn][Dd][Ss]:\n(.*)" list "${top_list}")
string(REGEX MATCHALL "\n  ([a-z][a-z0-9_-]*)[ ]+([^\n]*)" lines "\n${CMAKE_MATCH_1}")
foreach(line ${lines})
  string(REGEX MATCH "\n  ([a-z][a-z0-9_-]*)[ ]+([^\n]*)" _ "${line}")
  set(command "${CMAKE_MATCH_1}")
  set(summary "${CMAKE_MATCH_2}")
  if(command STREQUAL "")
    continue()
  endif()
  execute_process(COMMAND "${PELLETCAL_PROGRAM}" ${command} --help OUTPUT_VARIABLE help RESULT_VARIABLE rc)
  if(rc EQUAL 0)
    pelletcal_man_page("pelletcal-${command}" "${summary}" "${help}")
    message(STATUS "Installing: ${PELLETCAL_MAN_DIR}/pelletcal-${command}.1")
  endif()
endforeach()
