# Install rules and the Debian package (issue 16 item 3), included by the top CMakeLists.txt.
#   cmake --install build --prefix P      P/bin/sphfem, P/share/sphfem/{cases,reports,scripts},
#                                         P/share/doc/sphfem/{README.md,*.md}
#   cmake -S . -B build-deb -DSPHFEM_NATIVE=OFF && cmake --build build-deb --target sphfem &&
#   (cd build-deb && cpack -G DEB)        sphfem_<version>_amd64.deb
# The data directory mirrors the source tree (apps/install_paths.h says why and how sphfem finds it).
include(GNUInstallDirs)

install(TARGETS sphfem RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
set(SPHFEM_INSTALL_DATA ${CMAKE_INSTALL_DATADIR}/sphfem)
# The shipped cases: case files, tolerances, experimental data and READMEs, not the C++ of cases/.
install(DIRECTORY ${PROJECT_SOURCE_DIR}/cases/ DESTINATION ${SPHFEM_INSTALL_DATA}/cases
        FILES_MATCHING PATTERN "*.toml" PATTERN "*.csv" PATTERN "*.md")
install(DIRECTORY ${PROJECT_SOURCE_DIR}/reports/ DESTINATION ${SPHFEM_INSTALL_DATA}/reports
        FILES_MATCHING PATTERN "*.py" PATTERN "out" EXCLUDE PATTERN "__pycache__" EXCLUDE)
# What scripts/validate.sh runs (the stability and FE MMS studies need a build tree's test
# executables and are skipped from an install).
install(PROGRAMS ${PROJECT_SOURCE_DIR}/scripts/validate.sh ${PROJECT_SOURCE_DIR}/scripts/mms_study.py
                 ${PROJECT_SOURCE_DIR}/scripts/mpi_study.py
                 ${PROJECT_SOURCE_DIR}/scripts/stability.sh
        DESTINATION ${SPHFEM_INSTALL_DATA}/scripts)
file(GLOB _sphfem_docs ${PROJECT_SOURCE_DIR}/docs/*.md)
install(FILES ${PROJECT_SOURCE_DIR}/README.md ${_sphfem_docs} DESTINATION ${CMAKE_INSTALL_DOCDIR})

# Debian package. Depends: the shared libraries the binary links (dpkg-shlibdeps: deal.II, VTK 9.1,
# fmt, OpenMP, ...) plus what the scripts need. A package is for any x86-64: it refuses to be built
# from a -march=native build (cmake/cpack_options.cmake).
set(CPACK_GENERATOR "DEB")
set(CPACK_PACKAGE_NAME "sphfem")
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_CONTACT "sphfem maintainers <sphfem@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY
    "Corrected-SPH solids and fluids with deal.II finite-element references, compare tools and report")
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION "science")
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_DEPENDS "bash, python3, python3-matplotlib, python3-numpy")
set(CPACK_PACKAGING_INSTALL_PREFIX "/usr")
set(CPACK_SPHFEM_NATIVE ${SPHFEM_NATIVE})
set(CPACK_PROJECT_CONFIG_FILE ${PROJECT_SOURCE_DIR}/cmake/cpack_options.cmake)
include(CPack)
