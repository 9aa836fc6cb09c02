# hil/balance_sim: a simulated MT-SICS laboratory balance on a pseudo-terminal and TCP.
add_library(granular_balance_sim STATIC src/simulated_balance.cpp)
add_library(granular::balance_sim ALIAS granular_balance_sim)
target_include_directories(granular_balance_sim PUBLIC include)
target_link_libraries(granular_balance_sim PUBLIC granular::common Threads::Threads
                      PRIVATE granular::balance fmt::fmt)
granular_warnings(granular_balance_sim)
