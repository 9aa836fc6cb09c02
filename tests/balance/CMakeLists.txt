granular_add_gtest(test_balance_protocol SOURCES test_balance_protocol.cpp
                   LIBS granular::balance LABELS unit)
granular_add_gtest(test_balance_client SOURCES test_balance_client.cpp
                   LIBS granular::balance LABELS unit)
granular_add_gtest(test_stream_settled_estimator SOURCES test_stream_settled_estimator.cpp
                   LIBS granular::balance LABELS unit)
