# Warnings for the project's own targets, linked PRIVATE (never global flags). gcc and clang
# both build the project clean with them; CELLPATH_WARNINGS_AS_ERRORS (on by default, so CI
# fails on a new warning) makes them errors. Third-party and generated code gets none.
add_library(cellpath_warnings INTERFACE)
target_compile_options(cellpath_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Wold-style-cast -Wcast-align
  -Wunused -Woverloaded-virtual -Wnull-dereference -Wdouble-promotion -Wformat=2
  $<$<BOOL:${CELLPATH_WARNINGS_AS_ERRORS}>:-Werror>)
