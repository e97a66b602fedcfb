# Read by cpack (CPACK_PROJECT_CONFIG_FILE, cmake/install.cmake): a package must run on any x86-64.
if(CPACK_SPHFEM_NATIVE)
  message(FATAL_ERROR "this build has SPHFEM_NATIVE=ON (-march=native): a package of it runs only on CPUs like "
                      "this one; configure a separate build with -DSPHFEM_NATIVE=OFF and run cpack there")
endif()
