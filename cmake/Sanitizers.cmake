# Sanitizer and fuzzing builds (issue 15, docs/DEVELOPING.md "Sanitizers, race checker, fuzzing").
#
#   SPHFEM_SANITIZE=address  AddressSanitizer + UndefinedBehaviorSanitizer (GCC or Clang). Any UB report
#                            aborts the test (-fno-sanitize-recover): a finding cannot scroll past green.
#   SPHFEM_SANITIZE=thread   ThreadSanitizer; Clang with LLVM's libomp only, run with libomp's Archer
#                            tool (OMP_TOOL_LIBRARIES=.../libarcher.so) so that TSan sees OpenMP's barriers,
#                            reductions and tasks as synchronisation. Needs SPHFEM_WITH_DEALII=OFF: deal.II
#                            links GCC's libgomp, and two OpenMP runtimes in one process defeat Archer.
#   SPHFEM_FUZZ=ON           libFuzzer harnesses of tests/fuzz/ (Clang; implies address): the project's
#                            code gets coverage instrumentation (-fsanitize=fuzzer-no-link).
#
# The flags are directory-wide compile and link options set before any target exists, so every target
# of every subdirectory (new sources included) gets them without per-file work. Sanitized code runs at
# -O1 with -g1 (readable stacks, ~2x the Release run time) and keeps assert()s on (no -DNDEBUG).
set(SPHFEM_SANITIZE "" CACHE STRING "Sanitizer build: '' (none), 'address' (ASan+UBSan) or 'thread' (TSan, Clang + libomp)")
set_property(CACHE SPHFEM_SANITIZE PROPERTY STRINGS "" address thread)
option(SPHFEM_FUZZ "Build the libFuzzer harnesses of tests/fuzz (Clang; implies SPHFEM_SANITIZE=address)" OFF)

if(SPHFEM_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "SPHFEM_FUZZ needs Clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++-14")
  endif()
  if(SPHFEM_SANITIZE STREQUAL "")
    set(SPHFEM_SANITIZE address CACHE STRING "" FORCE)
  elseif(NOT SPHFEM_SANITIZE STREQUAL "address")
    message(FATAL_ERROR "SPHFEM_FUZZ goes with SPHFEM_SANITIZE=address, not '${SPHFEM_SANITIZE}'")
  endif()
endif()

if(SPHFEM_SANITIZE STREQUAL "")
  return()
endif()

if(SPHFEM_SANITIZE STREQUAL "address")
  # UBSan without the five checks that guard memory accesses (null, object-size, pointer-overflow,
  # alignment, vptr): each puts a test on every load and store of the inlined Eigen / deal.II templates,
  # and together they made the ASan+UBSan compile of fem_reference/explicit_solid_3d.cpp 2.7x longer
  # (90 s against 33 s, session 9, docs/DEVELOPING.md "Budget"). ASan checks those same accesses at run
  # time (a null or wild pointer is its SEGV report; an access past an object is a redzone hit); what
  # UBSan keeps is what ASan cannot see: signed overflow, shifts, division by zero, array bounds, bool
  # and enum loads, missing returns, unreachable code, VLA bounds, nonnull attributes, builtins.
  set(_sphfem_san -fsanitize=address,undefined -fno-sanitize=null,object-size,pointer-overflow,alignment,vptr
                  -fno-sanitize-recover=undefined)
elseif(SPHFEM_SANITIZE STREQUAL "thread")
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "SPHFEM_SANITIZE=thread needs Clang with libomp (Archer): -DCMAKE_CXX_COMPILER=clang++-14")
  endif()
  if(SPHFEM_WITH_DEALII)
    message(FATAL_ERROR "SPHFEM_SANITIZE=thread needs -DSPHFEM_WITH_DEALII=OFF: deal.II links libgomp, and a "
                        "second OpenMP runtime in the process hides its synchronisation from Archer")
  endif()
  set(_sphfem_san -fsanitize=thread)
else()
  message(FATAL_ERROR "SPHFEM_SANITIZE='${SPHFEM_SANITIZE}': expected '', 'address' or 'thread'")
endif()

# -g1: line tables only, which is all a sanitizer's stack trace prints (function, file, line); full
# -g debug information of the deal.II and Eigen templates is most of the sanitizer tree's compile time.
add_compile_options(${_sphfem_san} -fno-omit-frame-pointer -g1)
add_link_options(${_sphfem_san})
if(SPHFEM_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()
# -O1: the sanitizers' documented setting (fast enough for the test suite, stacks still exact).
set(CMAKE_CXX_FLAGS_RELEASE "-O1 -fno-math-errno")
message(STATUS "Sanitizer build: ${_sphfem_san} (-O1 -g1, assertions on)")
