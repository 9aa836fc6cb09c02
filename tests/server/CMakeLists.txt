granular_add_gtest(test_server_api
  SOURCES test_server_api.cpp
  LIBS granular::server granular::supervisor granular::store PkgConfig::CPP_HTTPLIB
       nlohmann_json::nlohmann_json
  LABELS unit)
# The real `granular` binary, killed with SIGKILL and restarted (five simulated doses).
granular_add_gtest(test_server_kill
  SOURCES test_serve_kill.cpp
  LIBS granular::store PkgConfig::CPP_HTTPLIB nlohmann_json::nlohmann_json
  LABELS integration slow TIMEOUT 900)
add_dependencies(test_server_kill granular)
