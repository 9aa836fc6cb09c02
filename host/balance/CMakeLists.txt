# host/balance: a client of laboratory balances that speak MT-SICS (serial or TCP).
# Depends on host/common only, plus fmt and Eigen (the stream's settled-value fit). protocol.cpp uses the standard library
# alone: the fuzz build (tests/fuzz) compiles it on its own.
add_library(granular_balance STATIC src/protocol.cpp src/transport.cpp src/client.cpp
            src/stream_settled_estimator.cpp)
add_library(granular::balance ALIAS granular_balance)
target_include_directories(granular_balance PUBLIC include)
target_link_libraries(granular_balance PUBLIC granular::common PRIVATE fmt::fmt Eigen3::Eigen)
granular_warnings(granular_balance)
