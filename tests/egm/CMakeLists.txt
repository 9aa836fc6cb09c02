granular_add_gtest(test_egm_client SOURCES test_messages.cpp test_client.cpp LIBS granular::egm granular::robot_sim LABELS unit)
# The keepalive over loopback UDP on the steady clock counts the robot's 4 ms cycles: a
# real-time test (label realtime, .ci/test runs it in the foreground; at nice 19 beside a
# rig dispense it counted 481 replies where 500 are the floor).
granular_add_gtest(test_egm_keepalive SOURCES test_keepalive.cpp LIBS granular::egm granular::robot_sim LABELS unit realtime)
