granular_add_gtest(test_egm_client SOURCES test_messages.cpp test_client.cpp test_keepalive.cpp LIBS granular::egm granular::robot_sim LABELS unit)
