# Read by cpack (CPACK_PROJECT_CONFIG_FILE, cmake/install.cmake): a package must run on any x86-64.
# `cpack -D CPACK_SPHFEM_STRUCTURE_CHECK=ON` lets CI package a -march=native tree into a scratch
# directory to check the package's contents and dependencies without a second build
# (scripts/install_check.sh --package-structure); such a package is never one to distribute.
if(CPACK_SPHFEM_NATIVE AND NOT CPACK_SPHFEM_STRUCTURE_CHECK)
  message(FATAL_ERROR "this build has SPHFEM_NATIVE=ON (-march=native): a package of it runs only on CPUs like "
                      "this one; configure a separate build with -DSPHFEM_NATIVE=OFF and run cpack there")
endif()
