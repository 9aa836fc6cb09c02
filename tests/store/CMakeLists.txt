granular_add_gtest(test_store_trials SOURCES test_store.cpp test_store_crash.cpp LIBS granular::store SQLite::SQLite3 LABELS unit)
