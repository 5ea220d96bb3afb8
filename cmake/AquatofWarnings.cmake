# Warnings are on for our own targets and the build is kept warning-clean.
# Third-party headers are included as SYSTEM by their imported targets.
function(aquatof_target_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow
                                           -Wnon-virtual-dtor -Wold-style-cast
                                           -Wcast-align -Wunused -Woverloaded-virtual
                                           -Wconversion -Wno-sign-conversion
                                           -Wdouble-promotion)
  # (-Wnull-dereference is left out: GCC 12 reports false positives inside libstdc++ at -O3.)
  if(AQUATOF_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()
option(AQUATOF_WERROR "Treat warnings as errors" ON)
