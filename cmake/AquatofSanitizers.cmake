# Sanitizer and fuzzing builds (README.md, "Reliability"). Both need clang; they apply to every
# target, ours and the tests, so that memory errors cross no uninstrumented boundary of our own.
# System libraries (Embree, TBB, OpenCV, Ceres, OpenEXR, yaml-cpp) stay uninstrumented: ASan
# still checks our accesses into their memory, TSan cannot see their internal synchronisation.
set(AQUATOF_SANITIZE "" CACHE STRING
    "Sanitizers for every target: empty, 'address,undefined' or 'thread' (clang only)")
option(AQUATOF_FUZZ "Build the libFuzzer harnesses in fuzz/ (clang; with AQUATOF_SANITIZE=address,undefined)" OFF)

if(AQUATOF_SANITIZE OR AQUATOF_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "AQUATOF_SANITIZE and AQUATOF_FUZZ need clang (-DCMAKE_CXX_COMPILER=clang++)")
  endif()
endif()

if(AQUATOF_SANITIZE)
  # Line tables are enough for symbolised reports and build much faster than full debug info.
  add_compile_options(-fsanitize=${AQUATOF_SANITIZE} -fno-omit-frame-pointer -gline-tables-only)
  add_link_options(-fsanitize=${AQUATOF_SANITIZE})
  if(AQUATOF_SANITIZE MATCHES "undefined")
    # Undefined behaviour is an error, not a message: the first one stops the process.
    add_compile_options(-fno-sanitize-recover=undefined)
  endif()
endif()

if(AQUATOF_FUZZ)
  if(NOT AQUATOF_SANITIZE MATCHES "address")
    message(FATAL_ERROR "AQUATOF_FUZZ needs AQUATOF_SANITIZE=address,undefined")
  endif()
  # Coverage feedback for libFuzzer in every library the harnesses reach; the harnesses
  # themselves link with -fsanitize=fuzzer (fuzz/CMakeLists.txt).
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()
