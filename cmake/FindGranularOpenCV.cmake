# Debian ships OpenCVConfig.cmake only in the umbrella libopencv-dev; the project needs just
# core, imgproc, imgcodecs, calib3d (camera calibration and undistortion) and videoio (a
# real cell's camera), so it finds those libraries directly and defines imported targets
# granular::opencv_<module>.
find_path(GRANULAR_OPENCV_INCLUDE_DIR opencv2/core.hpp PATH_SUFFIXES opencv4 REQUIRED)
foreach(module core imgproc imgcodecs calib3d videoio)
  find_library(GRANULAR_OPENCV_${module}_LIBRARY opencv_${module})
  if(GRANULAR_OPENCV_${module}_LIBRARY AND NOT TARGET granular::opencv_${module})
    add_library(granular::opencv_${module} UNKNOWN IMPORTED)
    set_target_properties(granular::opencv_${module} PROPERTIES
      IMPORTED_LOCATION ${GRANULAR_OPENCV_${module}_LIBRARY}
      INTERFACE_INCLUDE_DIRECTORIES ${GRANULAR_OPENCV_INCLUDE_DIR})
  endif()
endforeach()
foreach(module core imgproc imgcodecs calib3d)
  if(NOT TARGET granular::opencv_${module})
    message(FATAL_ERROR "OpenCV ${module} not found: apt-get install libopencv-${module}-dev")
  endif()
endforeach()
