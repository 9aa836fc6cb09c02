# The Debian package: cpack builds it from this build tree, the test unpacks it into a
# temporary root (no dpkg -i, no root needed) and runs the installed `granular` from there.
add_test(NAME install.package_runs_from_a_temporary_root
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/package_runs.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(install.package_runs_from_a_temporary_root PROPERTIES
                     LABELS "integration;slow" TIMEOUT 600 RESOURCE_LOCK granular_package)
