# Installation and packaging of the host build: `cmake --install build/host --prefix DIR`
# puts the programs under DIR/bin and their data under DIR/share/granular; `cpack -G DEB`
# (run in build/host) builds a Debian package of the same tree. The programs find their data
# relative to themselves (host/common: data_directory()), so the build tree mirrors the
# layout: build/host/share/granular links to the source folders.
include(GNUInstallDirs)

set(GRANULAR_DATA_FOLDERS
  motion=${PROJECT_SOURCE_DIR}/host/motion/data
  materials=${PROJECT_SOURCE_DIR}/hil/world/materials
  cells=${PROJECT_SOURCE_DIR}/host/supervisor/cells
  controller=${PROJECT_SOURCE_DIR}/host/hardware/controller
  web=${PROJECT_SOURCE_DIR}/host/server/web)

file(MAKE_DIRECTORY ${PROJECT_BINARY_DIR}/share/granular)
foreach(entry IN LISTS GRANULAR_DATA_FOLDERS)
  string(REPLACE "=" ";" pair ${entry})
  list(GET pair 0 name)
  list(GET pair 1 source)
  if(NOT IS_SYMLINK ${PROJECT_BINARY_DIR}/share/granular/${name})
    file(CREATE_LINK ${source} ${PROJECT_BINARY_DIR}/share/granular/${name} SYMBOLIC)
  endif()
  install(DIRECTORY ${source}/ DESTINATION ${CMAKE_INSTALL_DATADIR}/granular/${name})
endforeach()

install(TARGETS granular granular-rig-world granular-rig-mcu granular-rig-robot granular-rig-camera
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(FILES ${PROJECT_SOURCE_DIR}/README.md ${PROJECT_SOURCE_DIR}/CHANGELOG.md
        DESTINATION ${CMAKE_INSTALL_DOCDIR} OPTIONAL)

set(CPACK_PACKAGE_NAME granular)
set(CPACK_PACKAGE_VENDOR "granular")
set(CPACK_PACKAGE_CONTACT "granular maintainers <maintainers@granular.invalid>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "${PROJECT_DESCRIPTION}")
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_GENERATOR DEB)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_ARCHITECTURE amd64)
# The runtime dependencies come from the programs' shared libraries (dpkg-shlibdeps).
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_PACKAGE_DIRECTORY ${PROJECT_BINARY_DIR}/package)
include(CPack)
