# host/: the cell PC program `granular` and its libraries. May depend on shared/ and Debian
# libraries; never on firmware internals or on hil/.
set(GRANULAR_HOST_COMPONENTS common can endeffector gpr motion egm perception store supervisor eval cli)
foreach(component IN LISTS GRANULAR_HOST_COMPONENTS)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${component}/CMakeLists.txt)
    add_subdirectory(${component})
  endif()
endforeach()
