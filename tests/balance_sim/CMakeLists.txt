granular_add_gtest(test_balance_sim_serving SOURCES test_balance_sim_serving.cpp
                   LIBS granular::balance_sim granular::balance LABELS unit)
