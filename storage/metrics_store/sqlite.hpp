#pragma once
// A thin layer over the SQLite C API for MetricsStore (private to storage/metrics_store/): one
// connection with a cache of prepared statements, a query that binds and steps one of
// them, and transactions. Every failure becomes an Error naming the database file and
// SQLite's own message ("database is locked", "file is not a database", ...).

#include <sqlite3.h>

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <unordered_map>

#include "core/common/error.hpp"

namespace dancerl::metrics_store::sql {

struct StatementDeleter {
  void operator()(sqlite3_stmt* statement) const { sqlite3_finalize(statement); }
};
using StatementPtr = std::unique_ptr<sqlite3_stmt, StatementDeleter>;

// One open database. Not thread-safe: one thread uses one connection.
class Connection {
 public:
  static Result<std::unique_ptr<Connection>> open(const std::string& path, bool read_only,
                                                  int busy_timeout_ms);
  ~Connection();
  Connection(const Connection&) = delete;
  Connection& operator=(const Connection&) = delete;

  // "path: <what>: <SQLite's message>" for the last failure on this connection, with a hint
  // for the failures a user can act on (a lock held too long, a file that is not ours).
  Error error(std::string_view what, int code) const;

  // Runs SQL without results (several statements separated by ';' are fine).
  Status exec(const char* sql, std::string_view what);

  // The cached prepared statement for `sql`, reset and with its bindings cleared; `what`
  // names the operation in the error.
  Result<sqlite3_stmt*> prepare(const std::string& sql, std::string_view what);

  // Runs `body` inside BEGIN IMMEDIATE ... COMMIT; rolls back when it fails (or throws).
  // Called from inside another transaction's body it runs `body` as part of that one (which
  // commits or rolls back the whole), so writes compose into one transaction.
  Status transaction(const std::function<Status()>& body, std::string_view what);

  // Runs `body` inside a read transaction (BEGIN ... COMMIT, no lock taken before the first
  // read): every statement in it sees the file as of that first read, whatever writers commit
  // meanwhile (WAL keeps that state for it). Inside another transaction: part of that one;
  // a transaction() inside a read transaction is refused.
  Status read_transaction(const std::function<Status()>& body, std::string_view what);

  // SQLite's primary result code of the last failure error() described (SQLITE_BUSY,
  // SQLITE_FULL, ...), so a caller can tell a lock that will pass from a full disk.
  int last_failure() const { return last_failure_; }
  void forget_failure() { last_failure_ = SQLITE_OK; }

  sqlite3* handle() const { return db_; }
  const std::string& path() const { return path_; }
  int busy_timeout_ms() const { return busy_timeout_ms_; }

 private:
  Connection(sqlite3* db, std::string path, int busy_timeout_ms)
      : db_(db), path_(std::move(path)), busy_timeout_ms_(busy_timeout_ms) {}

  sqlite3* db_;
  std::string path_;
  int busy_timeout_ms_;
  mutable int last_failure_ = SQLITE_OK;
  Status run_transaction(bool read, const std::function<Status()>& body, std::string_view what);

  int transaction_depth_ = 0;  // transaction() bodies running
  bool reading_ = false;       // the open transaction is a read_transaction()
  std::unordered_map<std::string, StatementPtr> statements_;
};

// Binds arguments in order and steps one prepared statement; resets it when destroyed.
class Query {
 public:
  Query(Connection& connection, sqlite3_stmt* statement, std::string_view what)
      : connection_(connection), statement_(statement), what_(what) {}
  ~Query() {
    sqlite3_reset(statement_);
    sqlite3_clear_bindings(statement_);
  }
  Query(const Query&) = delete;
  Query& operator=(const Query&) = delete;

  Query& arg(std::string_view text);
  Query& arg(const char* text) { return arg(std::string_view(text)); }  // not the bool one
  Query& arg(int64_t value);
  Query& arg(double value);  // NaN is stored as NULL (SQLite has no NaN)
  Query& arg(bool value) { return arg(static_cast<int64_t>(value ? 1 : 0)); }
  Query& arg(int value) { return arg(static_cast<int64_t>(value)); }

  // true: a row is ready to read; false: the statement is done.
  Result<bool> step();
  // Steps to the end, ignoring rows.
  Status run();
  // Rows changed by the last run (0 when INSERT OR IGNORE ignored the row).
  int changes() const { return sqlite3_changes(connection_.handle()); }

  int64_t int64(int column) const { return sqlite3_column_int64(statement_, column); }
  double real(int column) const;  // NULL reads as NaN
  std::string text(int column) const;
  bool is_null(int column) const { return sqlite3_column_type(statement_, column) == SQLITE_NULL; }

 private:
  void check_bind(int code);

  Connection& connection_;
  sqlite3_stmt* statement_;
  std::string_view what_;
  int next_ = 1;
  int bind_error_ = SQLITE_OK;
};

}  // namespace dancerl::metrics_store::sql
