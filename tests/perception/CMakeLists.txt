granular_add_gtest(test_perception_analysis
  SOURCES test_calibration_camera.cpp test_segmentation.cpp test_score_clusters_paths.cpp test_scoop_inputs.cpp
          test_config_cli.cpp
  LIBS granular::test_cli_runner granular::perception granular::opencv_imgcodecs
  LABELS unit)
