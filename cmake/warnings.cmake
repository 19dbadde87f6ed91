# Warning flags shared by every project target (linked PRIVATE so users of the libraries
# are not forced to compile with them).
# -Wnull-dereference is left out: GCC 12 reports false positives inside libstdc++ strings.
add_library(pelletcal_warnings INTERFACE)
target_compile_options(pelletcal_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Wold-style-cast -Wcast-align
  -Woverloaded-virtual -Wdouble-promotion -Wformat=2 -Wimplicit-fallthrough)
if(PELLETCAL_WERROR)
  target_compile_options(pelletcal_warnings INTERFACE -Werror)
endif()

if(PELLETCAL_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# Program version recorded in every output file.
set(PELLETCAL_VERSION_STRING "${PROJECT_VERSION}")
