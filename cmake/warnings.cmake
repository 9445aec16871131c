# Warnings for the project's own targets, linked PRIVATE (never global flags). gcc and clang
# both build the project clean with them; CELLPATH_WARNINGS_AS_ERRORS (on by default, so CI
# fails on a new warning) makes them errors. Third-party and generated code gets none.
#
# Not errors in gcc's sanitizer builds: gcc's manual warns that sanitizers raise the rate of
# false positives, -Wmaybe-uninitialized above all, and advises against -Werror with them (gcc
# 12 with -fsanitize=address flags libstdc++'s own <regex>). The Release build holds gcc to
# -Werror and the fuzz build (ASan, UBSan) clang.
add_library(cellpath_warnings INTERFACE)
target_compile_options(cellpath_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Wold-style-cast -Wcast-align
  -Wunused -Woverloaded-virtual -Wnull-dereference -Wdouble-promotion -Wformat=2)
if(CELLPATH_WARNINGS_AS_ERRORS AND NOT (CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND
                                        (CELLPATH_ENABLE_SANITIZERS OR CELLPATH_ENABLE_TSAN)))
  target_compile_options(cellpath_warnings INTERFACE -Werror)
endif()
