granular_add_gtest(test_store_trials SOURCES test_store.cpp test_store_crash.cpp test_dosing_records.cpp LIBS granular::store SQLite::SQLite3 nlohmann_json::nlohmann_json LABELS unit)
