#pragma once
// A thin RAII wrapper over a sqlite3 connection and its statements (internal to the store).
#include <sqlite3.h>

#include <cstdint>
#include <optional>
#include <string>

namespace granular::store {

/// One prepared statement. Binding is 1-based as in SQLite. Errors throw std::runtime_error
/// with SQLite's message.
class Statement {
 public:
  Statement(sqlite3* db, const char* sql);
  ~Statement();
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;

  Statement& bind(int index, double value);
  Statement& bind(int index, std::int64_t value);
  Statement& bind(int index, int value) { return bind(index, static_cast<std::int64_t>(value)); }
  Statement& bind(int index, const std::string& value);
  Statement& bind_null(int index);
  Statement& bind(int index, const std::optional<double>& value);
  /// Steps once: true while a row is available, false when done.
  bool step();
  /// Steps to completion (for statements without rows).
  void run();

  [[nodiscard]] double column_double(int index) const;
  [[nodiscard]] std::int64_t column_int(int index) const;
  [[nodiscard]] std::string column_text(int index) const;
  [[nodiscard]] bool column_is_null(int index) const;

 private:
  sqlite3* db_;
  sqlite3_stmt* stmt_ = nullptr;
};

class SqliteHandle {
 public:
  /// Opens or creates the file. Throws std::runtime_error if SQLite cannot open it.
  explicit SqliteHandle(const std::string& path);
  ~SqliteHandle();
  SqliteHandle(const SqliteHandle&) = delete;
  SqliteHandle& operator=(const SqliteHandle&) = delete;

  /// Runs one or more statements without results. Throws std::runtime_error on error.
  void exec(const std::string& sql);
  [[nodiscard]] sqlite3* get() const { return db_; }
  [[nodiscard]] std::int64_t last_insert_id() const;
  [[nodiscard]] int changes() const;

 private:
  sqlite3* db_ = nullptr;
};

}  // namespace granular::store
