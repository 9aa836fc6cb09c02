# host/store: the SQLite trial store (every scoop, stroke, pour and shake, every dispense).
# Also the dosing jobs and the hash-chained dosing records. OpenSSL's libcrypto gives the
# SHA-256 of a store's content and of each dosing record.
add_library(granular_store STATIC src/store.cpp src/sqlite_handle.cpp src/csv_export.cpp
  src/trial_columns.cpp src/dosing_store.cpp)
add_library(granular::store ALIAS granular_store)
target_include_directories(granular_store PUBLIC include PRIVATE src)
target_compile_features(granular_store PUBLIC cxx_std_20)
target_link_libraries(granular_store PUBLIC granular::common PRIVATE SQLite::SQLite3 OpenSSL::Crypto nlohmann_json::nlohmann_json fmt::fmt)
granular_warnings(granular_store)
