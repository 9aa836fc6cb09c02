# host/server: the cell as a lab instrument: `granular serve`, a queue of dosing jobs run
# one at a time on the cell's thread, the dosing records, the HTTP API and its server-sent
# events (Debian's cpp-httplib, found with pkg-config; its flags carry the TLS and
# compression switches the library was built with).
find_package(PkgConfig REQUIRED)
pkg_check_modules(CPP_HTTPLIB REQUIRED IMPORTED_TARGET GLOBAL cpp-httplib)

add_library(granular_server STATIC src/server.cpp src/job_runner.cpp src/event_hub.cpp
  src/cell_stop.cpp src/json_views.cpp src/serve_command.cpp)
add_library(granular::server ALIAS granular_server)
target_include_directories(granular_server PUBLIC include PRIVATE src)
target_compile_features(granular_server PUBLIC cxx_std_20)
target_link_libraries(granular_server
  PUBLIC granular::supervisor granular::store granular::common CLI11::CLI11 Threads::Threads
  PRIVATE PkgConfig::CPP_HTTPLIB OpenSSL::Crypto nlohmann_json::nlohmann_json fmt::fmt)
granular_warnings(granular_server)
