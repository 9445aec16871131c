# Warnings for the project's own targets, linked PRIVATE (never global flags).
add_library(cellpath_warnings INTERFACE)
target_compile_options(cellpath_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Wold-style-cast -Wcast-align
  -Wunused -Woverloaded-virtual -Wnull-dereference -Wdouble-promotion -Wformat=2)
